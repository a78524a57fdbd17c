#include "server/service/server_options.h"

#include "absl/strings/str_cat.h"

namespace disktune {

absl::Status ServerOptions::Validate() const {
  const size_t colon = address.rfind(':');
  if (address.empty() || colon == std::string::npos || colon == 0 || colon + 1 == address.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("address must be HOST:PORT (e.g. 127.0.0.1:50051), got \"", address, "\""));
  }
  if (max_disks_per_session <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_disks_per_session must be > 0, got ", max_disks_per_session));
  }
  if (max_boundary_work_per_session <= 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "max_boundary_work_per_session must be > 0, got ", max_boundary_work_per_session));
  }
  if (max_sessions <= 0) {
    return absl::InvalidArgumentError(absl::StrCat("max_sessions must be > 0, got ", max_sessions));
  }
  // A points chunk is up to 786,432 bytes of payload; leave room for it.
  constexpr int kMinMessageBytes = 4 << 20;
  if (max_message_bytes < kMinMessageBytes) {
    return absl::InvalidArgumentError(absl::StrCat(
        "max_message_bytes must be >= ", kMinMessageBytes, ", got ", max_message_bytes));
  }
  return absl::OkStatus();
}

}  // namespace disktune

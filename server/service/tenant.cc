#include "server/service/tenant.h"

#include "absl/strings/str_cat.h"

namespace disktune {

absl::Status TenantQuota::Validate(absl::string_view where) const {
  if (max_sessions < 0 || max_disks < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": max_sessions and max_disks must be >= 0 (0: no limit)"));
  }
  if (!(memory_share > 0 && memory_share <= 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": memory_share must be in (0, 1], got ", memory_share));
  }
  return absl::OkStatus();
}

}  // namespace disktune

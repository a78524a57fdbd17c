// The one mapping from the engine's absl::Status to the gRPC status a handler returns.
#ifndef DISKTUNE_SERVER_SERVICE_STATUS_UTIL_H_
#define DISKTUNE_SERVER_SERVICE_STATUS_UTIL_H_

#include <cstddef>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "grpcpp/support/status.h"

namespace disktune {

// Request text as error messages echo it: control characters, quotes, backslashes and non-ASCII
// bytes C-escaped (a NUL byte becomes \x00), so that a message is always printable and cannot
// forge lines in a client's log; cut to `max_bytes` of the input with "..." after. Every
// message that quotes what the caller sent goes through this.
std::string EscapeForMessage(absl::string_view text, size_t max_bytes = 100);

// Same canonical code, same message. Codes outside the canonical set become UNKNOWN.
grpc::Status ToGrpcStatus(const absl::Status& status);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_STATUS_UTIL_H_

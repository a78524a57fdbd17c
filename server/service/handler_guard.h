// The last line of defence of every handler: an exception that escapes it (std::bad_alloc from a
// container, a CGAL precondition, anything a worker thread handed back) becomes a status with a
// message instead of reaching gRPC's thread, and the server lives on.
#ifndef DISKTUNE_SERVER_SERVICE_HANDLER_GUARD_H_
#define DISKTUNE_SERVER_SERVICE_HANDLER_GUARD_H_

#include "absl/functional/function_ref.h"
#include "absl/status/status.h"

namespace disktune {

// body(), or RESOURCE_EXHAUSTED for std::bad_alloc (and std::length_error: a size beyond what a
// container can hold), INTERNAL for any other exception, each saying what happened.
absl::Status Guarded(absl::FunctionRef<absl::Status()> body) noexcept;

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_HANDLER_GUARD_H_

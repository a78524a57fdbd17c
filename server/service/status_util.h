// The one mapping from the engine's absl::Status to the gRPC status a handler returns.
#ifndef DISKTUNE_SERVER_SERVICE_STATUS_UTIL_H_
#define DISKTUNE_SERVER_SERVICE_STATUS_UTIL_H_

#include "absl/status/status.h"
#include "grpcpp/support/status.h"

namespace disktune {

// Same canonical code, same message. Codes outside the canonical set become UNKNOWN.
grpc::Status ToGrpcStatus(const absl::Status& status);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_STATUS_UTIL_H_

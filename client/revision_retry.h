// A mesh file or picture needs the triangles (GetMesh) and the vertices (StreamPoints) of one
// revision; a Tune between the two calls changes it. The one retry loop for that.
#ifndef DISKTUNE_CLIENT_REVISION_RETRY_H_
#define DISKTUNE_CLIENT_REVISION_RETRY_H_

#include <functional>

#include "grpcpp/grpcpp.h"

namespace disktune::cli {

// Reads, in all, before giving up: a tune that keeps the session changing for that long is better
// waited out by the user than raced.
inline constexpr int kRevisionAttempts = 3;

// Calls `read` (which sets *same_revision when its reads agree) until they agree, at most
// `attempts` times. A failed read ends it with that status; reads that never agree give ABORTED.
grpc::Status RetryUntilOneRevision(const std::function<grpc::Status(bool* same_revision)>& read,
                                   int attempts = kRevisionAttempts);

}  // namespace disktune::cli

#endif  // DISKTUNE_CLIENT_REVISION_RETRY_H_

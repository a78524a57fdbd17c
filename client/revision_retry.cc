#include "client/revision_retry.h"

namespace disktune::cli {

grpc::Status RetryUntilOneRevision(const std::function<grpc::Status(bool* same_revision)>& read,
                                   int attempts) {
  for (int attempt = 0; attempt < attempts; ++attempt) {
    bool same_revision = false;
    const grpc::Status status = read(&same_revision);
    if (!status.ok() || same_revision) return status;
  }
  return grpc::Status(grpc::StatusCode::ABORTED,
                      "the session kept changing (is a tune running?); its mesh and points came "
                      "from different revisions; retry when it is idle");
}

}  // namespace disktune::cli

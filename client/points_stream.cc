#include "client/points_stream.h"

#include <memory>

namespace disktune::cli {

namespace v1 = disktune::v1;

bool PointsStreamCheck::Accept(const v1::PointsChunk& chunk) {
  if (chunk.offset() != disks_ || (total_ >= 0 && chunk.total() != total_) ||
      (revision_ >= 0 && chunk.revision() != revision_) || chunk.xyr_size() % 3 != 0 ||
      (chunk.z_size() != 0 && 3 * chunk.z_size() != chunk.xyr_size())) {
    return false;
  }
  total_ = chunk.total();
  revision_ = chunk.revision();
  disks_ += chunk.xyr_size() / 3;
  return true;
}

grpc::Status StreamPoints(Client& client, const std::string& name,
                          const std::function<void(const v1::PointsChunk&)>& on_chunk,
                          int64_t* revision) {
  v1::StreamPointsRequest request;
  request.set_name(name);
  grpc::ClientContext context;
  client.Prepare(&context, SessionIdOf(request));
  std::unique_ptr<grpc::ClientReader<v1::PointsChunk>> reader =
      client.stub().StreamPoints(&context, request);
  PointsStreamCheck check;
  v1::PointsChunk chunk;
  bool consistent = true;
  while (reader->Read(&chunk)) {
    if (!check.Accept(chunk)) {
      consistent = false;
      context.TryCancel();
      break;
    }
    on_chunk(chunk);
  }
  const grpc::Status status = reader->Finish();
  if (revision != nullptr) *revision = check.revision();
  if (!consistent) {
    return grpc::Status(grpc::StatusCode::DATA_LOSS,
                        "the server sent an inconsistent points stream");
  }
  if (status.ok() && !check.Complete()) {
    return grpc::Status(grpc::StatusCode::DATA_LOSS, "the points stream ended early");
  }
  return status;
}

grpc::Status FetchCenters(Client& client, const std::string& name, std::vector<double>* xy,
                          int64_t* revision, std::vector<double>* radii, std::vector<double>* z) {
  xy->clear();
  if (radii != nullptr) radii->clear();
  if (z != nullptr) z->clear();
  return StreamPoints(
      client, name,
      [&](const v1::PointsChunk& chunk) {
        for (int k = 0; k < chunk.xyr_size(); k += 3) {
          xy->push_back(chunk.xyr(k));
          xy->push_back(chunk.xyr(k + 1));
          if (radii != nullptr) radii->push_back(chunk.xyr(k + 2));
        }
        if (z != nullptr) z->insert(z->end(), chunk.z().begin(), chunk.z().end());
      },
      revision);
}

}  // namespace disktune::cli

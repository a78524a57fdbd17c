#include "client/mesh_stream.h"

#include <memory>

#include "client/points_stream.h"
#include "client/revision_retry.h"

namespace disktune::cli {

namespace v1 = disktune::v1;

grpc::Status FetchMesh(Client& client, const std::string& name, SessionMesh* mesh) {
  v1::GetMeshRequest request;
  request.set_name(name);
  grpc::ClientContext context;
  client.Prepare(&context, SessionIdOf(request));
  std::unique_ptr<grpc::ClientReader<v1::MeshChunk>> reader =
      client.stub().GetMesh(&context, request);
  mesh->triangles.clear();
  mesh->offsets.clear();
  v1::MeshChunk chunk;
  bool first = true, consistent = true;
  while (reader->Read(&chunk)) {
    if (chunk.triangle_offset() != static_cast<int64_t>(mesh->triangles.size() / 3) ||
        (!first && chunk.revision() != mesh->header.revision())) {
      consistent = false;
      context.TryCancel();
      break;
    }
    mesh->triangles.insert(mesh->triangles.end(), chunk.triangles().begin(),
                           chunk.triangles().end());
    mesh->offsets.insert(mesh->offsets.end(), chunk.offsets().begin(), chunk.offsets().end());
    if (first) {
      mesh->header = chunk;
      mesh->header.clear_triangles();
      mesh->header.clear_offsets();
      first = false;
    }
  }
  const grpc::Status status = reader->Finish();
  if (!consistent || (status.ok() && (first || static_cast<int64_t>(mesh->triangles.size() / 3) !=
                                                   mesh->header.triangle_count()))) {
    return grpc::Status(grpc::StatusCode::DATA_LOSS, "the server sent an inconsistent mesh stream");
  }
  return status;
}

grpc::Status FetchMeshAndCenters(Client& client, const std::string& name, SessionMesh* mesh) {
  return RetryUntilOneRevision([&](bool* same_revision) {
    grpc::Status status = FetchMesh(client, name, mesh);
    if (!status.ok()) return status;
    int64_t points_revision = -1;
    status = FetchCenters(client, name, &mesh->xy, &points_revision, nullptr, &mesh->z);
    *same_revision = points_revision == mesh->header.revision();
    return status;
  });
}

}  // namespace disktune::cli

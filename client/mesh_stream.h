// The reader of GetMesh in the client (`mesh`, `render --what mesh|angles`), and the mesh with its
// vertices from one revision.
#ifndef DISKTUNE_CLIENT_MESH_STREAM_H_
#define DISKTUNE_CLIENT_MESH_STREAM_H_

#include <cstdint>
#include <string>
#include <vector>

#include "client/connection.h"
#include "disktune/v1/packing_service.pb.h"
#include "grpcpp/grpcpp.h"

namespace disktune::cli {

struct SessionMesh {
  // The first chunk's figures, its triangles and offsets cleared.
  disktune::v1::MeshChunk header;
  std::vector<int32_t> triangles;  // 3 vertex indices a triangle
  std::vector<int32_t> offsets;    // 6 a triangle on the torus, else none
  std::vector<double> xy;          // the vertices, 2 a disk (FetchMeshAndCenters only)
  std::vector<double> z;           // their z on a surface session, else empty (the same)
};

// The mesh's chunks gathered; DATA_LOSS when they do not join up (offsets, revision, count).
grpc::Status FetchMesh(Client& client, const std::string& name, SessionMesh* mesh);

// The mesh and the centres of its vertices, both of one revision (RetryUntilOneRevision).
grpc::Status FetchMeshAndCenters(Client& client, const std::string& name, SessionMesh* mesh);

}  // namespace disktune::cli

#endif  // DISKTUNE_CLIENT_MESH_STREAM_H_

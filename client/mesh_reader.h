// Reading a surface domain from OFF, OBJ or PLY (ASCII or binary little-endian), chosen by the
// file's extension. Polygons of more than three vertices are split into a fan of triangles from
// their first vertex. Geometry is judged by the server (NaN, degenerate or repeated triangles,
// non-manifold edges); the reader refuses what it cannot read, saying "FILE:LINE: ..." (binary
// PLY: "FILE: byte N: ..."), and counts over the server's caps before reading on.
#ifndef DISKTUNE_CLIENT_MESH_READER_H_
#define DISKTUNE_CLIENT_MESH_READER_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace disktune::cli {

struct MeshData {
  std::vector<double> coordinates;  // x, y, z of each vertex in turn
  std::vector<int32_t> indices;     // three vertex indices (0-based) of each triangle in turn
};

// INVALID_ARGUMENT with the place for what cannot be read; NOT_FOUND for a missing file.
absl::StatusOr<MeshData> ReadMeshFile(const std::string& path);
// The same on text already read; `format` is "off", "obj" or "ply" and `name` is the file's name
// for the messages.
absl::StatusOr<MeshData> ReadMesh(const std::string& bytes, const std::string& format,
                                  const std::string& name);

// Per-vertex radii for a surface domain (`create --vertex-radii FILE`): whitespace-separated
// numbers, any number a line, `#` to the end of a line a comment, exactly `vertex_count` of them
// (one per vertex of the mesh, in its order). INVALID_ARGUMENT "FILE:LINE: \"x\" is not a
// number", or "FILE: holds N radii; the mesh has V vertices (one radius per vertex)" (with the
// line of the first extra one when there are too many); NOT_FOUND for a missing file. Values are
// judged by the server (finite, > 0, 1-Lipschitz), as the mesh's are.
absl::StatusOr<std::vector<double>> ReadVertexRadii(const std::string& text,
                                                    const std::string& name, size_t vertex_count);
absl::StatusOr<std::vector<double>> ReadVertexRadiiFile(const std::string& path,
                                                        size_t vertex_count);

}  // namespace disktune::cli

#endif  // DISKTUNE_CLIENT_MESH_READER_H_

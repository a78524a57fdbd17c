// Gmsh for the fibre RVE exports: runs the `gmsh` command on a .geo (a 2D mesh into an ASCII
// MSH 4.1 file) and reads such a file back (nodes, the triangles of each surface, the periodic
// node links), so that the client can write the Abaqus .inp from it. Plain C++ and POSIX: Gmsh is
// a separate program, looked up on PATH, not a library the client links.
#ifndef DISKTUNE_CLIENT_GMSH_MESH_H_
#define DISKTUNE_CLIENT_GMSH_MESH_H_

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace disktune {

struct GmshMesh {
  struct Node {
    uint64_t tag = 0;
    double x = 0;
    double y = 0;
  };
  // The triangles (node tags) of one surface entity.
  struct SurfaceTriangles {
    int surface = 0;
    std::vector<std::array<uint64_t, 3>> triangles;
  };
  std::vector<Node> nodes;
  std::vector<SurfaceTriangles> surfaces;
  // (node, its master node) for every node of a periodic curve or point ($Periodic).
  std::vector<std::pair<uint64_t, uint64_t>> periodic_nodes;
};

// Reads an ASCII MSH 4.1 file's text: the nodes, the 3-node triangles (element type 2) by
// surface, the periodic links. INVALID_ARGUMENT for another format or a malformed file.
absl::StatusOr<GmshMesh> ReadGmshMsh41(std::string_view text);

// Runs `gmsh geo_path -2 -format msh41 -o msh_path` (the gmsh of PATH) and waits for it; its
// output goes to log_path. FAILED_PRECONDITION when gmsh cannot be started (not installed: the
// message says which package), INTERNAL when it fails (with the log's last lines).
absl::Status RunGmsh(const std::string& geo_path, const std::string& msh_path,
                     const std::string& log_path);

}  // namespace disktune

#endif  // DISKTUNE_CLIENT_GMSH_MESH_H_

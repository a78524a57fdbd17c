// The restricted Delaunay triangulation of a surface packing (issue 13 item 5): the dual of the
// restricted Voronoi diagram, a triangle (i, j, k) for every point of S where the cells of i, j
// and k meet, with the centres as its 3D vertices. Where S is thinner than the centres' spacing
// (homer's and elk's thin parts) the cell of a centre can come in several pieces, reaching across
// to the other side: each cell keeps only its piece connected (across input edges) to its centre,
// the others go to the next nearest centres (issue 13, "keep the connected part of each restricted
// cell"), so that the triple points are those of a diagram of connected cells. Checked before it
// is returned: it must be a 2-manifold (no edge in more than two triangles; on a closed input no
// boundary edge and every centre a vertex) with the input's Euler characteristic, else the
// sampling is too coarse.
//
// Variable sizing (packing.radii filled): the dual of the restricted power diagram (the
// restricted regular triangulation, RestrictedVoronoi's cells with radical planes), the diagram
// the verifier checks coverage on; where the radii are equal it is the restricted Delaunay
// triangulation. A centre hidden by its neighbours' powers (possible only for radii far steeper
// than the sampler's packings have) leaves no vertex and the mesh is refused as above.
#ifndef DISKTUNE_SERVER_ENGINE_MESH_RESTRICTED_DELAUNAY_MESH_H_
#define DISKTUNE_SERVER_ENGINE_MESH_RESTRICTED_DELAUNAY_MESH_H_

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "server/engine/base/run_control.h"
#include "server/engine/domain/surface_mesh.h"
#include "server/engine/geometry/geometry3.h"
#include "server/engine/mesh/mesh_quality.h"
#include "server/engine/packing/surface_packing.h"

namespace disktune {

struct SurfaceTriangleMesh {
  // The packing's centres, in its order (vertex i is centre i).
  std::vector<Point3> vertices;
  // Oriented as the input triangle their triple point lies on.
  std::vector<MeshTriangle> triangles;
  int64_t edge_count = 0;
  int64_t boundary_edge_count = 0;
  int64_t euler_characteristic = 0;
};

// The figures of a surface mesh that need no plane: counts, corner angles (3D), obtuse triangles
// (obtuse.h's rule), edge lengths over the triangles' sides (so the mean counts an interior edge
// twice) and their unit. The histograms and the Voronoi aspects are left empty.
MeshQuality SurfaceMeshQuality(const SurfaceTriangleMesh& mesh, double edge_length_unit);

// FAILED_PRECONDITION, saying what is wrong (edges in more than two triangles, boundary edges on
// a closed surface, the Euler characteristic found against the input's), when the triangulation
// is not a 2-manifold of the input's topology: the sampling is too coarse; use a smaller radius.
// CANCELLED or DEADLINE_EXCEEDED when `control` stops it.
absl::StatusOr<SurfaceTriangleMesh> RestrictedDelaunayMesh(const SurfaceMesh& mesh,
                                                           const SurfacePacking& packing,
                                                           const RunControl& control = {});

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_MESH_RESTRICTED_DELAUNAY_MESH_H_

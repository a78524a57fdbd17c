// Quality figures of a triangle mesh (Table 3 and Figure 8 of the paper): angles, obtuse
// triangles, edge lengths and Voronoi cell aspect ratios, on planar or periodic meshes.
#ifndef DISKTUNE_SERVER_ENGINE_MESH_MESH_QUALITY_H_
#define DISKTUNE_SERVER_ENGINE_MESH_MESH_QUALITY_H_

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "server/engine/mesh/delaunay_mesh.h"

namespace disktune {

// Counts over [lo, hi) in equal bins; values outside are clamped into the first or last bin.
struct Histogram {
  double lo = 0;
  double hi = 0;
  std::vector<int64_t> counts;
  double bin_width() const { return counts.empty() ? 0 : (hi - lo) / counts.size(); }
};

struct MeshQualityOptions {
  // Corner angles in degrees over [0, 180].
  int angle_bins = 180;
  // Edge lengths over [0, edge_length_range) in units of `edge_length_unit`; a unit <= 0 means
  // the mean edge length (pass the disk radius r for lengths in r, where MPS edges lie in [1, 2]).
  double edge_length_unit = 0;
  double edge_length_range = 3;
  int edge_length_bins = 150;
  // Voronoi aspect ratios over [1, aspect_range) (MPS cells lie in [1, 2]).
  double aspect_range = 3;
  int aspect_bins = 200;
};

struct MeshQuality {
  int64_t vertex_count = 0;
  int64_t triangle_count = 0;
  int64_t edge_count = 0;
  int64_t boundary_edge_count = 0;
  // Over every corner of every triangle, in degrees (0 and 0 for an empty mesh).
  double min_angle_deg = 0;
  double max_angle_deg = 0;
  double mean_min_angle_deg = 0;  // the mean over triangles of their smallest angle
  // Triangles with an angle above 90 + 1e-9 degrees.
  int64_t obtuse_count = 0;
  // Over every edge once.
  double min_edge_length = 0;
  double max_edge_length = 0;
  double mean_edge_length = 0;
  // min_edge_length / max_edge_length, Table 3's L_min.
  double l_min = 0;
  Histogram angles;        // every corner
  Histogram edge_lengths;  // every edge once, in units of edge_length_unit
  double edge_length_unit = 0;
  // Voronoi cell aspect ratio of each vertex whose triangle fan is closed (every vertex of a torus
  // mesh; interior vertices of a planar one), else 0: the largest distance from the site to its
  // cell's vertices (the circumcentres of its triangles, i.e. their largest circumradius) over the
  // smallest distance from the site to its cell's edges (half its shortest edge, as the cell's
  // edges lie on the bisectors of its Delaunay edges): the circumradius over the inradius of the
  // cell as seen from its site. 2/sqrt(3) for a triangular lattice; at most 2 for a maximal,
  // conflict-free uniform packing (R <= r, edges >= r).
  std::vector<double> voronoi_aspect;
  int64_t voronoi_cell_count = 0;  // the vertices with a closed fan
  double mean_voronoi_aspect = 0;
  double max_voronoi_aspect = 0;
  Histogram voronoi_aspects;
};

// The figures of `mesh`, whose triangles are counter-clockwise and, on the torus, unwrapped by
// their offsets. INVALID_ARGUMENT when an index is out of range, the offsets do not match the
// triangles, or an option is out of range.
absl::StatusOr<MeshQuality> ComputeMeshQuality(const TriangleMesh& mesh,
                                               const MeshQualityOptions& options = {});

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_MESH_MESH_QUALITY_H_

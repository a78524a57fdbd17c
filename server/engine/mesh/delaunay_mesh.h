// The Delaunay triangulation of a packing's centres as plain values (paper sections 4 and 6):
// on the torus the periodic triangulation, every triangle once with the periods that place its
// vertices next to each other; in a polygon the Delaunay triangles whose centroid lies in D.
#ifndef DISKTUNE_SERVER_ENGINE_MESH_DELAUNAY_MESH_H_
#define DISKTUNE_SERVER_ENGINE_MESH_DELAUNAY_MESH_H_

#include <array>
#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "server/engine/base/run_control.h"
#include "server/engine/geometry/geometry.h"
#include "server/engine/packing/packing.h"

namespace disktune {

// A translation by whole periods of the torus: vertex v of a triangle is drawn at
// vertices[v] + period * (x, y).
struct PeriodOffset {
  int8_t x = 0;
  int8_t y = 0;
  friend bool operator==(const PeriodOffset&, const PeriodOffset&) = default;
};

struct TriangleMesh {
  // The packing's centres, in packing order (indices are disk indices).
  std::vector<Point2> vertices;
  // Counter-clockwise vertex indices.
  std::vector<std::array<int32_t, 3>> triangles;
  // Torus only (empty otherwise): per triangle, the offset of each of its three vertices. The
  // first vertex has offset (0, 0) and lies in the square; the others lie within a period of it.
  std::vector<std::array<PeriodOffset, 3>> offsets;
  // Torus side, 0 when the mesh is planar.
  double period = 0;

  bool periodic() const { return period > 0; }
  int64_t triangle_count() const { return static_cast<int64_t>(triangles.size()); }
  // Corner k of triangle t, unwrapped by its offset.
  Point2 corner(int64_t t, int k) const {
    const Point2 p = vertices[triangles[t][k]];
    if (offsets.empty()) return p;
    const PeriodOffset o = offsets[t][k];
    return {p.x + period * o.x, p.y + period * o.y};
  }
};

// Torus: the periodic Delaunay triangulation of the centres, exactly 2N triangles (Euler
// characteristic 0), built as the plain triangulation of the centres and a ghost band of copies
// across the square's edges (as packing_verifier does); a periodic triangle is kept once, from
// the copy in which the lexicographically smallest of its (index, offset) vertices has offset
// (0, 0). The band is widened until every kept triangle's empty circle lies inside it; when
// cocircular centres make copies disagree, CGAL's Periodic_2_Delaunay_triangulation_2 (which
// breaks such ties consistently) is used instead.
// Polygon: the Delaunay triangles of the centres whose centroid lies in D. For a
// boundary-conforming packing (one with pinned disks, SampleBoundaryConformingPacking) it is the
// constrained Delaunay triangulation (CGAL Constrained_Delaunay_triangulation_2) with every
// boundary sub-segment between consecutive pinned points (BoundarySubsegments) as a constraint,
// keeping the triangles an odd number of constraints in from the outside: the sub-segments are
// then edges of the mesh, no triangle crosses the boundary, and the triangles tile D
// exactly when every polygon vertex is pinned (a skipped vertex is cut off by a chord). Plain
// Delaunay alone can miss such an edge where other parts of D come close (thin gaps, across a
// hole); away from those the constrained triangulation is the Delaunay one.
// Errors: INVALID_ARGUMENT for non-finite or coincident centres, FAILED_PRECONDITION when a
// torus packing is too sparse to triangulate periodically, CANCELLED / DEADLINE_EXCEEDED from
// `control` (polled between stages), INTERNAL when CGAL throws, RESOURCE_EXHAUSTED when out of
// memory. Fewer than 3 centres (or all collinear, in a polygon) give an empty mesh.
absl::StatusOr<TriangleMesh> DelaunayMesh(const Packing& packing, const RunControl& control = {});

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_MESH_DELAUNAY_MESH_H_

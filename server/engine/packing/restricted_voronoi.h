// The restricted Voronoi diagram of a surface packing: for each input triangle t and each centre
// i within 2 r of it, the cell of i in t, the convex polygon of t's points no other centre is
// nearer to (clipped by the bisector planes of i's neighbours within 4 r, nearest first, until
// the next bisector lies beyond the cell). Within 2 r of its centre a cell is exact: no centre
// farther than 4 r can be nearer there. The verifier takes the largest gap from its vertices, the
// restricted Delaunay mesh its triple points (the vertices where three cells meet).
//
// Variable sizing (packing.radii filled): the restricted power diagram instead, each triangle
// clipped by the radical planes |x - p_i|^2 - r_i^2 = |x - p_j|^2 - r_j^2 (the weighted bisector
// planes), with r read as R, the largest radius: cells for the centres within 2 R of a triangle,
// neighbours within 4.25 R, exact within 2 R of their centre.
#ifndef DISKTUNE_SERVER_ENGINE_PACKING_RESTRICTED_VORONOI_H_
#define DISKTUNE_SERVER_ENGINE_PACKING_RESTRICTED_VORONOI_H_

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/functional/function_ref.h"
#include "absl/status/status.h"
#include "server/engine/base/run_control.h"
#include "server/engine/domain/surface_mesh.h"
#include "server/engine/geometry/geometry3.h"
#include "server/engine/geometry/point_grid3.h"
#include "server/engine/packing/surface_packing.h"

namespace disktune {

// A vertex of a cell, and the wall along the cell's edge from it to the next vertex: a neighbour
// centre's index (the bisector with it), or kTriangleEdge for an edge of the input triangle.
struct CellVertex {
  Point3 p;
  int32_t wall = 0;
};
inline constexpr int32_t kTriangleEdge = -1;

// The power (radical) plane of centre c with weight wc = r_c^2 and q with wq = r_q^2 (both 0:
// the bisector): the half-space {x : (q - c).x <= offset} nearer c in power, offset as returned.
inline double PowerPlaneOffset(Point3 c, double wc, Point3 q, double wq) {
  double offset = 0.5 * (Dot(q - Point3{}, q - Point3{}) - Dot(c - Point3{}, c - Point3{}));
  if (wc != 0 || wq != 0) offset += 0.5 * (wc - wq);
  return offset;
}

// Whether the power plane with a neighbour at squared distance d2 lies beyond a cell whose
// vertices are at most sqrt(reach2) from c, as must every farther neighbour's: the plane lies at
// least (d2 - w) / (2 sqrt(d2)) from c, w = R^2 - r_c^2 (0 when uniform: d2 > 4 reach2), which
// grows with d2, so a walk of the neighbours by distance stops there.
inline bool PowerPlaneBeyondReach(double d2, double w, double reach2) {
  if (w == 0) return d2 > 4 * reach2;
  return d2 > w && (d2 - w) * (d2 - w) > 4 * d2 * reach2;
}

class RestrictedVoronoi {
 public:
  // The neighbour lists of every centre within 4 r, nearest first. The packing's triangles
  // must index the mesh (the verifier checks it first).
  RestrictedVoronoi(const SurfaceMesh& mesh, const SurfacePacking& packing);

  // Centre i's neighbours within 4 r (variable: 4.25 R), nearest first.
  std::span<const int32_t> neighbours(size_t i) const {
    return {ids_.data() + first_[i], ids_.data() + first_[i + 1]};
  }

  // visit(t, i, cell) for every triangle t and every centre i within 2 r of it (a cell may be
  // empty); `has_centres` is false for a triangle farther than 2 r from every centre, which is
  // visited once with i = -1. CANCELLED or DEADLINE_EXCEEDED when `control` stops it.
  absl::Status ForEachCell(
      const RunControl& control,
      absl::FunctionRef<void(int64_t t, int32_t i, const std::vector<CellVertex>& cell)> visit)
      const {
    return ForEachCell(control, nullptr, visit);
  }
  // The same with some centres left out of some triangles: `excluded`, when not null, holds per
  // triangle the centres that neither get a cell there nor clip the others' cells there (the
  // restricted Delaunay mesh drops the pieces of a cell not connected to its centre this way).
  absl::Status ForEachCell(
      const RunControl& control, const std::vector<std::vector<int32_t>>* excluded,
      absl::FunctionRef<void(int64_t t, int32_t i, const std::vector<CellVertex>& cell)> visit)
      const;

 private:
  const SurfaceMesh& mesh_;
  const SurfacePacking& packing_;
  double r_;         // r, or the largest radius R
  PointGrid3 grid_;  // the centres, cells of side r (R)
  std::vector<int64_t> first_;
  std::vector<int32_t> ids_;
};

// The thin-part rule of restricted cells (issue 13, "keep the connected part of each restricted
// cell"): where S is thinner than the centres' spacing (homer's and elk's thin parts) a centre's
// cell can come in several pieces, reaching across to the other side; only the piece connected
// (across input edges) to the piece on the centre's own triangle is its cell, the others are left
// to the next nearest centres. Fed the cells of some centres on every triangle they reach (Add),
// Resolve joins each centre's pieces that meet along an input edge; then detached() are the
// pieces to leave out ((triangle, centre) pairs) and Reaches(i, t) says whether centre i, left
// out of t, is to be put back (its connected cell now reaches an edge of t from the other side).
// The caller applies both and clips the cells again, until nothing changes (at most
// kMaxPieceRounds rounds of leaving out). The restricted Delaunay mesh applies it to the whole
// packing, the surface tuners to their live cells near each change.
class CellPieces {
 public:
  explicit CellPieces(const SurfaceMesh& mesh) : mesh_(mesh) {}

  // Rounds of leaving pieces out; each round hands the pieces left out to the next nearest
  // centres, whose cells may in turn be cut (rare past the second round).
  static constexpr int kMaxPieceRounds = 8;

  void Clear();
  // Centre i's cell on triangle t (ignored when it has fewer than 3 vertices).
  void Add(int64_t t, int32_t i, const std::vector<CellVertex>& cell);
  // Joins the pieces; home(i) is centre i's triangle. A centre with no piece there keeps all.
  void Resolve(absl::FunctionRef<int64_t(int32_t)> home);
  // After Resolve: the pieces not connected to their centre's, by triangle then centre.
  const std::vector<std::pair<int64_t, int32_t>>& detached() const { return detached_; }
  // After Resolve: whether centre i's connected cell has a side along an edge of triangle t.
  bool Reaches(int32_t i, int64_t t) const;

 private:
  struct EdgeSpan {
    uint64_t edge;
    int32_t i;
    double lo, hi;  // along the edge, from its lower-indexed vertex
    int32_t piece;
  };
  int32_t Find(int32_t x);

  const SurfaceMesh& mesh_;
  std::vector<std::pair<int64_t, int32_t>> pieces_;  // (t, i)
  std::vector<EdgeSpan> spans_;
  std::vector<int32_t> parent_;  // union-find over pieces_
  std::vector<std::pair<int64_t, int32_t>> detached_;
  std::vector<std::pair<uint64_t, int32_t>> reached_;  // (edge, centre), sorted
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_PACKING_RESTRICTED_VORONOI_H_

// Voids and their corners (guide section 5). The void of a set S of disks is the part of D that
// S covers and no other disk covers. Its corners are the crossings of two circles of remaining
// disks, of a remaining circle with the boundary of D and the polygon vertices that lie in the
// closure of the union of S's disks and strictly inside no remaining disk; where the void reaches
// the outer circle of S (only when the packing was not maximal there), the crossings of S's
// circles with remaining circles, with each other and with the boundary count as well.
//
// Everything is computed in a local frame: on the torus, positions are the reference centre (the
// first disk of S) plus minimum-image displacements, so a void that straddles the seam is one
// piece; Domain::Wrap maps a local point to its stored position. In polygon domains the local
// frame is the global one. The predicates are written through the power distance
// w(x, disk) = |x - c|^2 - r^2 of each disk with its own radius, so variable radii work where
// each disk's radius comes from the packing (paper section 5).
#ifndef DISKTUNE_SERVER_ENGINE_PHASES_VOID_CORNERS_H_
#define DISKTUNE_SERVER_ENGINE_PHASES_VOID_CORNERS_H_

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "absl/status/statusor.h"
#include "server/engine/domain/domain.h"
#include "server/engine/geometry/geometry.h"
#include "server/engine/packing/packing.h"

namespace disktune {

// A disk in the local frame of a void.
struct LocalDisk {
  int32_t index = -1;  // packing index; -1 for a candidate not in the packing
  Point2 center;       // local coordinates
  double radius = 0;
};

// The power distance of x from the disk: negative inside, zero on the circle.
inline double PowerDistance(Point2 x, const LocalDisk& d) {
  return SquaredDistance(x, d.center) - d.radius * d.radius;
}
// |x - c| < r (1 - eps): x may not take a centre (guide section 2).
inline bool StrictlyInside(Point2 x, const LocalDisk& d) {
  const double r = d.radius * (1 - kEps);
  return SquaredDistance(x, d.center) < r * r;
}
// |x - c| <= r (1 + eps): x is covered by the disk (guide section 2).
inline bool CoveredBy(Point2 x, const LocalDisk& d) {
  const double r = d.radius * (1 + kEps);
  return SquaredDistance(x, d.center) <= r * r;
}

// The void of S, in local coordinates (see the file comment).
struct LocalVoid {
  Point2 reference;                  // stored centre of the first disk of S: the frame's origin
  std::vector<LocalDisk> removed;    // S
  std::vector<LocalDisk> remaining;  // every other disk whose circle may meet a disk of S
  std::vector<Point2> corners;       // local; distinct within r * eps
  // Some corners are points standing for a crossing-free circle of S (see ComputeCorners).
  bool circle_points = false;
};

class VoidCornerFinder {
 public:
  // Indexes the boundary of `domain` for local queries. On the torus the side must be at least
  // 8 * max_radius, so that minimum images of a void's neighbourhood are unique; otherwise
  // FAILED_PRECONDITION. max_radius must be finite and > 0.
  static absl::StatusOr<VoidCornerFinder> Create(const Domain& domain, double max_radius);

  // The void of the disks `removed` of `packing` (distinct indices, at least one, each disk within
  // 2 r_max of the first), with its remaining neighbours and corners. `packing` must be on the
  // domain the finder was created for.
  LocalVoid Find(const Packing& packing, std::span<const int32_t> removed) const;
  // As Find, reusing the buffers of *out.
  void Find(const Packing& packing, std::span<const int32_t> removed, LocalVoid* out) const;

  // Recomputes v->corners from v->removed and v->remaining (for instance after disks were
  // appended to v->remaining: the corners of the partial void that is left).
  // A disk of S whose circle crosses nothing is wholly void or wholly covered; four points of
  // its circle then stand for it (the corner-free void of an isolated disk).
  void ComputeCorners(LocalVoid* v) const;
  // Appends `disk` to v->remaining and updates v->corners to those of the partial void left, as
  // ComputeCorners would (up to order), in time linear in the neighbours: the old corners not
  // strictly inside the disk plus the admissible crossings on its circle.
  void AddRemaining(LocalVoid* v, const LocalDisk& disk) const;

  // True when `candidates` (local, radius given) together with v.remaining cover the void of
  // v.removed: its corners are all strictly inside a candidate, and, unless `uniform` radii let
  // that alone decide (guide section 5), the partial void left has no corner either.
  bool CoversVoid(const LocalVoid& v, std::span<const LocalDisk> candidates, bool uniform) const;

  // Local coordinates of a stored position p in the frame of `reference`.
  Point2 ToLocal(Point2 reference, Point2 p) const {
    return domain_.periodic() ? reference + domain_.Displacement(reference, p) : p;
  }
  const Domain& domain() const { return domain_; }

 private:
  void Consider(const LocalVoid& v, Point2 x, int s1, int s2, bool check_domain,
                std::vector<Point2>* corners) const;
  // Fills the scratch with the boundary edges and vertices near the disks of S.
  void GatherBoundary(const std::vector<LocalDisk>& removed) const;
  VoidCornerFinder(Domain domain, double max_radius);

  Domain domain_;
  double max_radius_ = 0;
  // A disk as the corner tests see it: centre and squared tolerance radii, precomputed once per
  // void rather than once per candidate corner.
  struct TestDisk {
    double x, y;
    double strict2;  // (r (1 - eps))^2: StrictlyInside
    double cover2;   // (r (1 + eps))^2: CoveredBy
  };
  // Fills the test scratch from v (S, then the remaining disks, in their order).
  void PrepareTests(const LocalVoid& v) const;

  // Scratch: a finder is used by one thread at a time.
  mutable std::vector<int32_t> segment_scratch_;
  mutable std::vector<Point2> vertex_scratch_;
  mutable std::vector<TestDisk> removed_tests_;
  // The remaining disks' tests as separate arrays padded to a multiple of kLanes with disks that
  // contain nothing: the covering test then runs branch-free over them (vectorised), which beats
  // an early-exit loop whose exit the branch predictor cannot guess.
  static constexpr size_t kLanes = 4;
  mutable std::vector<double> remaining_x_, remaining_y_, remaining_strict2_;
  // True when x is strictly inside some remaining disk (StrictlyInside).
  bool StrictlyInsideRemaining(Point2 x) const;
  mutable std::vector<int> crossing_counts_;
  mutable std::vector<int32_t> pair_scratch_;
  mutable std::vector<Point2> point_scratch_;
  mutable LocalVoid rest_scratch_;  // CoversVoid
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_PHASES_VOID_CORNERS_H_

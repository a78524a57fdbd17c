// A disk packing: centres in a domain, radii from a sizing function, and a background grid
// for neighbour queries. It enforces nothing by itself: the sampler and the tuning phases
// keep it conflict-free and maximal, and packing_verifier checks that they did.
#ifndef DISKTUNE_SERVER_ENGINE_PACKING_PACKING_H_
#define DISKTUNE_SERVER_ENGINE_PACKING_PACKING_H_

#include <cmath>
#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/geometry/background_grid.h"
#include "server/engine/geometry/geometry.h"
#include "server/engine/packing/packing_changes.h"

namespace disktune {

class Packing {
 public:
  // `sizing` must be bound to `domain` (SizingFunction::BindTo).
  Packing(Domain domain, SizingFunction sizing);

  const Domain& domain() const { return domain_; }
  const SizingFunction& sizing() const { return sizing_; }
  int64_t size() const { return static_cast<int64_t>(centers_.size()); }
  bool empty() const { return centers_.empty(); }
  Point2 center(int32_t i) const { return centers_[i]; }
  double radius(int32_t i) const { return radii_.empty() ? uniform_radius_ : radii_[i]; }
  const std::vector<Point2>& centers() const { return centers_; }
  // Empty when the sizing is uniform.
  const std::vector<double>& radii() const { return radii_; }
  double max_radius() const { return sizing_.max_radius(); }
  // Pinned disks (boundary-conforming packings) are never moved nor removed by tuning.
  bool pinned(int32_t i) const { return !pinned_.empty() && pinned_[i] != 0; }
  int64_t pinned_count() const { return pinned_count_; }

  // Adds a disk centred at p (wrapped into the torus) with radius r(p); returns its index.
  int32_t Add(Point2 p);
  // As Add, and marks the disk pinned.
  int32_t AddPinned(Point2 p);
  // Removes disk i; the last disk takes index i (and its pinned flag).
  void Remove(int32_t i);
  // Moves disk i to p (wrapped), with radius r(p); its pinned flag stays.
  void Move(int32_t i, Point2 p);
  void Reserve(size_t n);
  // Removes every disk (the grid keeps its cells: refilling costs no allocation).
  void Clear();

  // Calls f(j, d) for every disk j whose centre lies within `dist` of p, where d is the
  // displacement from p to centre j (minimum image on the torus).
  template <typename F>
  void ForEachWithin(Point2 p, double dist, F&& f) const {
    const double d2max = dist * dist;
    grid_.ForEachCandidate(p, dist, [&](int32_t j) {
      const Vector2 d = domain_.Displacement(p, centers_[j]);
      if (SquaredLength(d) <= d2max) f(j, d);
    });
  }

  // As ForEachWithin, for the centres in the square of half-side `half` around p.
  template <typename F>
  void ForEachInSquare(Point2 p, double half, F&& f) const {
    grid_.ForEachCandidate(p, half, [&](int32_t j) {
      const Vector2 d = domain_.Displacement(p, centers_[j]);
      if (std::abs(d.x) <= half && std::abs(d.y) <= half) f(j, d);
    });
  }

  // Change tracking, so that a revision can be stored as the slots a slice changed rather than
  // a copy (packing_changes.h): while on, Add, Remove, Move and Clear note the slots they change
  // (a bit test each, and a slot's old disk at its first change). A copy does not track.
  void StartTrackingChanges() { tracker_.Start(size(), radius_square_sum_); }
  void StopTrackingChanges() { tracker_.Stop(); }
  bool tracking_changes() const { return tracker_.on(); }
  // The changes since tracking started or since the last TakeChanges; empty when not tracking.
  PackingChanges TakeChanges();
  // Applies changes taken from a packing equal to this one (or read back from a store), after
  // which the two hold the same disks in the same slots, bit for bit, with the same density.
  // INVALID_ARGUMENT, the packing unchanged, when they do not fit: another base size, a slot
  // given twice or out of range, a new slot missing, a centre not finite or far outside D.
  // Tracking, if on, starts anew from the result.
  absl::Status ApplyChanges(const PackingChanges& changes);
  // The running sum of r^2 behind density().
  double radius_square_sum() const { return radius_square_sum_; }

  // x is covered when |x - p_j| <= r_j (1 + eps) for some j.
  bool Covers(Point2 x) const;
  // x may take a new or moved centre when |x - p_j| >= r_j (1 - eps) for every j != ignore.
  bool AcceptsCenter(Point2 x, int32_t ignore = -1) const;
  // sum pi (r_i / 2)^2 / area(D).
  double density() const;
  // Bytes held for the disks and the grid (the session memory figure).
  size_t MemoryBytes() const;

 private:
  void Touch(int32_t i) {
    if (tracker_.on())
      tracker_.Touch(i, i < size() ? centers_[i] : Point2{}, i < size() && pinned(i));
  }
  void SetPinned(int32_t i, bool pinned);

  Domain domain_;
  SizingFunction sizing_;
  double uniform_radius_ = 0;
  std::vector<Point2> centers_;
  std::vector<double> radii_;
  double radius_square_sum_ = 0;  // for density(); exact for uniform sizing
  // One flag a disk once a disk is pinned; empty (no cost) in packings without pinned disks.
  std::vector<uint8_t> pinned_;
  int64_t pinned_count_ = 0;
  BackgroundGrid grid_;
  PackingChangeTracker tracker_;
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_PACKING_PACKING_H_

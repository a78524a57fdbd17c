// Phase II of density-decreasing tuning: neighbour-attractor ejection (paper section 3, Figure 5).
// A disk p chosen uniformly at random attracts its neighbours: each neighbour q in turn (random
// order) moves to q', the point of segment pq closest to p at which q still covers its own void
// and lies inside no other disk except perhaps p's. q' is found on the segment's parameter line:
// the intersection of the intervals within r of each of q's void corners, minus the intervals
// inside other disks, gives the allowed set, and its point nearest p is q'. p is removed as soon
// as its remaining void is covered. When every neighbour has moved and p's void is still open, p
// moves to the centre of the minimum enclosing circle of its remaining void's corners (projected
// out of a disk that holds it, or else sampled in the region that covers the corners); when no
// such position exists, p and its neighbours are put back.
//
// Variable radii (paper section 5): q's radius at q' differs from its radius now, so q' may not
// cover q's void. The search then follows the radius (the covering interval for the radius at the
// point found, a few times) and then bisects between q' and q, where the paper tries
// q'' = q + 0.9 (q' - q) up to three times; an ejection whose attracted disks grew by more than
// p's removal takes is undone, so the density never rises.
//
// Every move keeps the packing maximal (the moved disk covers its own void) and conflict-free
// apart from p, whose conflicts are resolved by its removal, its move, or the rollback.
#ifndef DISKTUNE_SERVER_ENGINE_PHASES_EJECT_NEIGHBOR_ATTRACTOR_H_
#define DISKTUNE_SERVER_ENGINE_PHASES_EJECT_NEIGHBOR_ATTRACTOR_H_

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "server/engine/packing/packing.h"
#include "server/engine/phases/tuning_random.h"
#include "server/engine/phases/void_corners.h"

namespace disktune {

struct NeighborAttractorEjectionOptions {
  // Samples drawn in the corner-covering region for p's new position when the centre of the
  // minimum enclosing circle and its projections are not accepted.
  int max_samples = 16;
};

// Disks that an attempt must not move or eject, and that keep other centres farther away than
// their radius (crystal-growth ejection: frozen disks with the dilated radius sqrt(3) r).
struct AttractorConstraints {
  std::span<const uint8_t> frozen;  // by packing index; empty: none frozen
  double frozen_exclusion = 0;      // the dilated radius of a frozen disk; <= its r: not dilated
};

// The smallest circle enclosing the points (Welzl's algorithm, iterative form).
struct Circle {
  Point2 center;
  double radius = 0;
};
Circle MinimumEnclosingCircle(std::span<const Point2> points);

class NeighborAttractorEjection {
 public:
  // For packings on `packing`'s domain and sizing. FAILED_PRECONDITION on a torus smaller than
  // 8 r_max (see VoidCornerFinder::Create).
  static absl::StatusOr<NeighborAttractorEjection> Create(
      const Packing& packing, const NeighborAttractorEjectionOptions& options = {});

  // One attempt on a disk chosen uniformly at random. The packing must be conflict-free and
  // maximal; it is so again afterwards, changed or not.
  PhaseAttempt Attempt(Packing& packing, TuningRng& rng);
  // One attempt on disk p (0 <= p < size), honouring `constraints` when given.
  PhaseAttempt AttemptAt(Packing& packing, int32_t p, TuningRng& rng,
                         const AttractorConstraints* constraints = nullptr);

  // The attracted position of neighbour q towards p (q's void taken in the current packing), as a
  // stored point; false when q cannot come closer to p. Exposed for tests and crystal growth.
  bool AttractedPosition(const Packing& packing, int32_t p, int32_t q,
                         const AttractorConstraints* constraints, Point2* out);

 private:
  NeighborAttractorEjection(VoidCornerFinder finder,
                            const NeighborAttractorEjectionOptions& options)
      : finder_(std::move(finder)), options_(options) {}

  // A position for p covering its remaining void (void_), accepted by the packing; false if none.
  bool RelocateTarget(const Packing& packing, int32_t p, TuningRng& rng, Point2* out);

  VoidCornerFinder finder_;
  NeighborAttractorEjectionOptions options_;
  LocalVoid void_;                                   // scratch, reused between attempts
  std::vector<int32_t> neighbours_;                  // scratch
  std::vector<std::pair<int32_t, Point2>> undo_;     // moved disks and their old positions
  std::vector<std::pair<double, double>> excluded_;  // scratch: forbidden parameter intervals
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_PHASES_EJECT_NEIGHBOR_ATTRACTOR_H_

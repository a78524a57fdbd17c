// Phase I of density-decreasing tuning: void-diameter ejection, the sifted-disk operation
// ([EMA*13], paper section 3). A disk a chosen uniformly at random and a random neighbour b (a disk
// whose circle meets a's) are candidates for removal. The centres x that cover every corner of
// their combined void form the intersection of the disks of radius r around the corners; the
// accepted ones among them (strictly inside no other disk, in D) form the sifting region. When
// rejection sampling in the exact bounding box of that intersection finds such an x, a moves to x
// and b is removed: one disk ejected, one moved. Uniform radii: a disk covers a void iff it covers
// its corners (guide section 5); variable radii: the partial void left is checked to have no
// corner either.
#ifndef DISKTUNE_SERVER_ENGINE_PHASES_EJECT_VOID_DIAMETER_H_
#define DISKTUNE_SERVER_ENGINE_PHASES_EJECT_VOID_DIAMETER_H_

#include <cstdint>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "server/engine/packing/packing.h"
#include "server/engine/phases/tuning_random.h"
#include "server/engine/phases/void_corners.h"

namespace disktune {

struct VoidDiameterEjectionOptions {
  // Uniform samples drawn in the bounding box of the corner-disk intersection before giving up.
  int max_samples = 24;
};

class VoidDiameterEjection {
 public:
  // For packings on `packing`'s domain and sizing. FAILED_PRECONDITION on a torus smaller than
  // 8 r_max (see VoidCornerFinder::Create).
  static absl::StatusOr<VoidDiameterEjection> Create(
      const Packing& packing, const VoidDiameterEjectionOptions& options = {});

  // One attempt on a random disk and a random neighbour. The packing must be conflict-free and
  // maximal; it is so again afterwards, changed or not.
  PhaseAttempt Attempt(Packing& packing, TuningRng& rng);
  // One attempt on disk a and a random neighbour of it.
  PhaseAttempt AttemptAt(Packing& packing, int32_t a, TuningRng& rng);
  // One attempt on the pair (a, b), a != b, b's circle meeting a's.
  PhaseAttempt AttemptOn(Packing& packing, int32_t a, int32_t b, TuningRng& rng);

 private:
  VoidDiameterEjection(VoidCornerFinder finder, const VoidDiameterEjectionOptions& options)
      : finder_(std::move(finder)), options_(options) {}

  VoidCornerFinder finder_;
  VoidDiameterEjectionOptions options_;
  LocalVoid void_;                   // scratch, reused between attempts
  std::vector<int32_t> neighbours_;  // scratch
};

// The bounding box of the intersection of the disks of radius `radius` centred at `centers`
// (non-empty); false when the intersection is empty. Its extreme points are extreme points of
// one disk or crossings of two circles that lie in every disk.
bool DiskIntersectionBox(const std::vector<Point2>& centers, double radius, Box2* box);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_PHASES_EJECT_VOID_DIAMETER_H_

// Phase I of density-increasing tuning: void-diameter injection (paper section 2; section 5 for
// variable radii). A disk p chosen uniformly at random is removed, leaving its void; new disks are
// placed, one at a time, at an end of the diameter of the (partial) void's corners, until the void
// is covered. p is thereby replaced by k >= 1 disks: k - 1 are injected and one counts as p moved.
// Every new centre is a void corner, which lies strictly inside no disk (guide section 2), so the
// packing stays conflict-free; it stays maximal because the loop ends only when the partial void
// has no corner left. With uniform radii an attempt that places one disk moves p to a corner
// (density unchanged, as in the paper); with variable radii it is undone unless the density rises.
#ifndef DISKTUNE_SERVER_ENGINE_PHASES_INJECT_VOID_DIAMETER_H_
#define DISKTUNE_SERVER_ENGINE_PHASES_INJECT_VOID_DIAMETER_H_

#include <algorithm>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "server/engine/packing/packing.h"
#include "server/engine/phases/tuning_random.h"
#include "server/engine/phases/void_corners.h"

namespace disktune {

struct VoidDiameterInjectionOptions {
  // An attempt that would need more new disks than this is undone (a safeguard: a void of one
  // disk of radius r holds about ten centres r apart).
  int max_new_disks = 32;
};

class VoidDiameterInjection {
 public:
  // For packings on `packing`'s domain and sizing. FAILED_PRECONDITION on a torus smaller than
  // 8 r_max (see VoidCornerFinder::Create).
  static absl::StatusOr<VoidDiameterInjection> Create(
      const Packing& packing, const VoidDiameterInjectionOptions& options = {});

  // One attempt on a disk chosen uniformly at random. The packing must be conflict-free and
  // maximal; it is so again afterwards, changed or not.
  PhaseAttempt Attempt(Packing& packing, TuningRng& rng);
  // One attempt on disk p (0 <= p < size).
  PhaseAttempt AttemptAt(Packing& packing, int32_t p, TuningRng& rng);

 private:
  VoidDiameterInjection(VoidCornerFinder finder, const VoidDiameterInjectionOptions& options)
      : finder_(std::move(finder)), options_(options) {}

  VoidCornerFinder finder_;
  VoidDiameterInjectionOptions options_;
  LocalVoid void_;              // scratch, reused between attempts
  std::vector<int32_t> added_;  // scratch
};

// The corner to place the next disk at, by index in `corners` (non-empty). Uniform radii: an
// end, chosen by `rng`, of the farthest pair. Variable radii (radius_at gives r at a local
// point): the corner with the largest weighted diameter max_i w(c, c_i), w(c, c_i) =
// |c - c_i|^2 - r(c)^2 (paper section 5).
template <typename RadiusAt>
int DiameterCorner(const std::vector<Point2>& corners, bool uniform, RadiusAt&& radius_at,
                   TuningRng& rng) {
  const int m = static_cast<int>(corners.size());
  if (m == 1) return 0;
  if (uniform) {
    int a = 0, b = 0;
    double best = -1;
    for (int i = 0; i < m; ++i) {
      for (int j = i + 1; j < m; ++j) {
        const double d2 = SquaredDistance(corners[i], corners[j]);
        if (d2 > best) best = d2, a = i, b = j;
      }
    }
    return UniformBit(rng) ? b : a;
  }
  int best_corner = 0;
  double best = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < m; ++i) {
    const double r = radius_at(corners[i]);
    double diameter = -std::numeric_limits<double>::infinity();
    for (int j = 0; j < m; ++j) {
      if (j != i) diameter = std::max(diameter, SquaredDistance(corners[i], corners[j]) - r * r);
    }
    if (diameter > best) best = diameter, best_corner = i;
  }
  return best_corner;
}

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_PHASES_INJECT_VOID_DIAMETER_H_

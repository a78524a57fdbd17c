// The pass bookkeeping the planar and the surface non-obtuse tuners share (non_obtuse_tuner.cc,
// surface_tuning.cc): their options' checks, a pass's targets (the vertices of obtuse triangles,
// once each, shuffled), the effort of later passes, when to give up, and the stop and counters a
// tuning ends with.
#ifndef DISKTUNE_SERVER_ENGINE_NONOBTUSE_NON_OBTUSE_PASSES_H_
#define DISKTUNE_SERVER_ENGINE_NONOBTUSE_NON_OBTUSE_PASSES_H_

#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "server/engine/base/random.h"
#include "server/engine/mesh/mesh_quality.h"
#include "server/engine/nonobtuse/non_obtuse_tuner.h"
#include "server/engine/nonobtuse/obtuse_repair.h"
#include "server/engine/tuning/run_budget.h"

namespace disktune {

// INVALID_ARGUMENT for negative budgets or fewer than one pass or idle pass.
inline absl::Status CheckNonObtuseOptions(const NonObtuseOptions& options) {
  if (absl::Status s = CheckBudgets(options); !s.ok()) return s;
  if (options.max_passes < 1) return absl::InvalidArgumentError("max_passes must be >= 1");
  if (options.max_idle_passes < 1) {
    return absl::InvalidArgumentError("max_idle_passes must be >= 1");
  }
  return absl::OkStatus();
}

// A pass begins on `targets` (each with a `vertex`; a vertex at several obtuse angles is worked on
// once a pass), in a random order; the pass is counted. False when there is no target.
template <typename Target>
bool BeginPass(std::vector<Target>* targets, TuningRng& rng, NonObtuseProgress* progress) {
  std::sort(targets->begin(), targets->end(),
            [](const Target& a, const Target& b) { return a.vertex < b.vertex; });
  targets->erase(std::unique(targets->begin(), targets->end(),
                             [](const Target& a, const Target& b) { return a.vertex == b.vertex; }),
                 targets->end());
  for (size_t i = targets->size(); i > 1; --i) {
    std::swap((*targets)[i - 1], (*targets)[UniformIndex(rng, i)]);
  }
  ++progress->passes;
  return !targets->empty();
}

// Whether another pass may follow the one that ended with `pass_repairs` repairs: fewer than
// max_idle_passes passes in a row repaired nothing (*idle_passes counts them) and fewer than
// max_passes have run. Passes that repair nothing work harder and draw again (resampling is
// random), but a few in a row will not do better.
inline bool MayPassAgain(const NonObtuseOptions& o, int64_t pass_repairs, int64_t passes,
                         int* idle_passes) {
  *idle_passes = pass_repairs == 0 ? *idle_passes + 1 : 0;
  return *idle_passes < o.max_idle_passes && passes < o.max_passes;
}

// Later passes are left with the stubborn triangles: more effort on each.
inline int RepairEffort(int64_t passes) {
  return static_cast<int>(std::min<int64_t>(8, 1 + passes / 2));
}

// The operation kept, counted by its kind (the counters in RepairKind's order).
inline void CountRepair(RepairKind kind, NonObtuseProgress* progress) {
  static_assert(static_cast<int>(RepairKind::kNone) == 0 &&
                static_cast<int>(RepairKind::kRelocation) == 1 &&
                static_cast<int>(RepairKind::kEjection) == 2 &&
                static_cast<int>(RepairKind::kInjection) == 3 &&
                static_cast<int>(RepairKind::kResampling) == 4);
  int64_t* const counter[] = {nullptr, &progress->relocations, &progress->ejections,
                              &progress->injections, &progress->resamplings};
  if (int64_t* const c = counter[static_cast<int>(kind)]; c != nullptr) ++*c;
}

// Whether a tuning stopped by `stop` ends without its final mesh (cancelled or out of time).
inline bool EndsWithoutMesh(NonObtuseStop stop) {
  return stop == NonObtuseStop::kCancelled || stop == NonObtuseStop::kDeadlineExceeded;
}

// The stop a tuning reports once its final mesh is known (non-obtuse or not, whatever the pass
// logic thought), the mesh's figures set in `progress`.
inline NonObtuseStop StopForFinalMesh(NonObtuseStop stop, const MeshQuality& final_quality,
                                      NonObtuseProgress* progress) {
  const int64_t left = final_quality.obtuse_count;
  progress->obtuse_count = left;
  progress->max_angle_deg = final_quality.max_angle_deg;
  if (left == 0 && stop == NonObtuseStop::kObtuseLeft) return NonObtuseStop::kNonObtuse;
  if (left > 0 && stop == NonObtuseStop::kNonObtuse) return NonObtuseStop::kObtuseLeft;
  return stop;
}

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_NONOBTUSE_NON_OBTUSE_PASSES_H_

// Phase III of density-increasing tuning: crystal-growth injection (paper section 2, Figure 4).
// A crystal of equilateral triangles of side r grows from a nucleus: two disks r apart, frozen.
// The crossings of a frozen disk's circle with its frozen neighbours' circles that lie strictly
// inside no frozen disk are attractor points. A mobile disk covering an attractor a moves to a
// after the disks a is strictly inside are deleted (so it conflicts with none); the void that the
// move and the deletions leave is refilled at void corners, as in void-diameter injection, until
// covered, which keeps the packing maximal; the disk then freezes and adds its own attractors.
// Mobile disks that cover no attractor are moved as in void-diameter injection.
//
// One Attempt() is one such local operation: an attractor drawn at random moves its nearest
// covering mobile disk; a share of attempts applies void-diameter injection to a random mobile
// disk; when no attractor is left, a new nucleus is seeded among mobile disks. The crystal (which
// disks are frozen, the attractors) lives in this object across attempts. A disk counts as frozen
// only while the packing still holds it at the position where it froze, so other phases may
// change the packing in between: their swap-removals and moves merely unfreeze disks. Uniform
// radii only.
#ifndef DISKTUNE_SERVER_ENGINE_PHASES_INJECT_CRYSTAL_GROWTH_H_
#define DISKTUNE_SERVER_ENGINE_PHASES_INJECT_CRYSTAL_GROWTH_H_

#include <cstdint>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "server/engine/packing/packing.h"
#include "server/engine/phases/inject_void_diameter.h"
#include "server/engine/phases/tuning_random.h"
#include "server/engine/phases/void_corners.h"

namespace disktune {

struct CrystalGrowthInjectionOptions {
  // A move whose void would need more new disks than this is undone (a safeguard).
  int max_new_disks = 32;
  // Share of the attempts, while attractors wait, that apply void-diameter injection to a random
  // mobile disk instead of growing the crystal. In [0, 1).
  double void_injection_share = 0.25;
  // Attractors come from frozen pairs at most this many r apart: 1 (within round-off) grows
  // the triangular lattice only; up to 2 admits every crossing of frozen circles.
  double attractor_pair_ratio = 1 + 1e-6;
  // Stale attractors (now inside a frozen disk, or covered by no mobile disk) one attempt may
  // drop before it gives up.
  int max_stale_attractors = 16;
};

class CrystalGrowthInjection {
 public:
  // For packings on `packing`'s domain and sizing. FAILED_PRECONDITION for a non-uniform sizing
  // or a torus smaller than 8 r; INVALID_ARGUMENT for bad options.
  static absl::StatusOr<CrystalGrowthInjection> Create(
      const Packing& packing, const CrystalGrowthInjectionOptions& options = {});

  // One local operation (see the file comment). The packing must be conflict-free and maximal;
  // it is so again afterwards, changed or not.
  PhaseAttempt Attempt(Packing& packing, TuningRng& rng);

  // Whether disk i is part of the crystal.
  bool IsFrozen(const Packing& packing, int32_t i) const;
  // Frozen disks (O(N): for tests and reports).
  int64_t FrozenCount(const Packing& packing) const;
  // Attractor points waiting (some may be stale).
  size_t attractor_count() const { return attractors_.size(); }

 private:
  CrystalGrowthInjection(VoidCornerFinder finder, VoidDiameterInjection void_injection,
                         const CrystalGrowthInjectionOptions& options)
      : finder_(std::move(finder)), void_injection_(std::move(void_injection)), options_(options) {}

  // Matches the frozen records to the packing's size (new disks are mobile).
  void Sync(const Packing& packing);
  // Moves mobile disk *m to the stored point a: deletes the disks a is strictly inside (none may
  // be frozen), refills the void left, and keeps the indices in `tracked` (and *m) valid across
  // the swap-removals. False, with the packing unchanged, when that cannot be done.
  bool MoveTo(Packing& packing, int32_t* m, Point2 a, std::vector<int32_t*> tracked, TuningRng& rng,
              PhaseAttempt* outcome);
  void Freeze(const Packing& packing, int32_t i);
  // Adds the attractors on disk i's circle: crossings with frozen neighbours' circles.
  void AddAttractors(const Packing& packing, int32_t i);
  PhaseAttempt Grow(Packing& packing, TuningRng& rng);
  PhaseAttempt Nucleate(Packing& packing, TuningRng& rng);
  PhaseAttempt MoveAsVoidInjection(Packing& packing, TuningRng& rng);

  VoidCornerFinder finder_;
  VoidDiameterInjection void_injection_;
  CrystalGrowthInjectionOptions options_;
  // Where each disk froze; NaN for a mobile disk. A disk is frozen while it is still there.
  std::vector<Point2> frozen_at_;
  std::vector<Point2> attractors_;  // stored positions
  LocalVoid void_;                  // scratch
  std::vector<int32_t> set_;        // scratch: the moved disk and the disks deleted for it
  std::vector<int32_t> added_;      // scratch
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_PHASES_INJECT_CRYSTAL_GROWTH_H_

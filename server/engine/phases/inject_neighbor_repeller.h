// Phase II of density-increasing tuning: neighbour-repeller injection (paper section 2; section 5
// for variable radii). Around a disk p chosen uniformly at random, p's neighbours q (disks whose
// circles meet p's) are visited in random order and each is moved to the corner c of its own void
// farthest from p: largest |c - p|^2, with variable radii the largest power distance
// w(c, p) = |c - p|^2 - r(c)^2, pushing the neighbourhood away from p. A corner of q's void lies
// strictly inside no other disk, so the move keeps the packing conflict-free (section 5's rule: a
// moved or new centre lies in no other disk, so no two disks cover each other's centres). If the
// moved disk (with its radius at c) no longer covers all of q's old void (the void of q's old
// disk, with q's new disk among the remaining ones, still has corners), the gap is filled as in
// void-diameter injection, one disk at a diameter corner (variable radii: the largest weighted
// diameter) at a time, and the attempt succeeds. When no neighbour opened a gap, void-diameter
// injection is applied to p itself (the moves stay, see keep_moves_without_gap). With variable
// radii an attempt never lowers the density: a move that opens no gap stays only when q's disk
// does not shrink, and an injection that adds less than the moves took is undone.
#ifndef DISKTUNE_SERVER_ENGINE_PHASES_INJECT_NEIGHBOR_REPELLER_H_
#define DISKTUNE_SERVER_ENGINE_PHASES_INJECT_NEIGHBOR_REPELLER_H_

#include <cstdint>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "server/engine/packing/packing.h"
#include "server/engine/phases/inject_void_diameter.h"
#include "server/engine/phases/tuning_random.h"
#include "server/engine/phases/void_corners.h"

namespace disktune {

struct NeighborRepellerInjectionOptions {
  // An attempt that would need more new disks than this to fill a gap is undone (a safeguard).
  int max_new_disks = 32;
  // Moves that opened no gap stay as relocations (the paper: "we move the next neighbor"); false
  // undoes them, so the packing changes only through an injection or the phase I fallback. Kept
  // moves relax the neighbourhood: on the unit torus, r = 0.02, phase II saturates at 0.78-0.80
  // with them and at 0.765 without.
  bool keep_moves_without_gap = true;
  // Where attempts start. 1: a disk chosen uniformly (the paper). Above 1: a disk with c other
  // centres within 2r is taken with weight min(1, loose_preference^(c0 - c)), c0 = floor(16 rho)
  // - 2 (16 rho: the mean of c at density rho), so attempts go where a gap can open. From MPS to
  // 0.75 at 10^5 disks, 4 takes a third fewer attempts and half the time, and the randomness
  // figures (|psi6|, low-frequency power) stay those of uniform choice (README).
  double loose_preference = 4;
};

class NeighborRepellerInjection {
 public:
  // For packings on `packing`'s domain and sizing. FAILED_PRECONDITION on a torus smaller than
  // 8 r_max (see VoidCornerFinder::Create); INVALID_ARGUMENT for bad options.
  static absl::StatusOr<NeighborRepellerInjection> Create(
      const Packing& packing, const NeighborRepellerInjectionOptions& options = {});

  // One attempt around a disk chosen uniformly at random. The packing must be conflict-free and
  // maximal; it is so again afterwards, changed or not.
  PhaseAttempt Attempt(Packing& packing, TuningRng& rng);
  // One attempt around disk p (0 <= p < size).
  PhaseAttempt AttemptAt(Packing& packing, int32_t p, TuningRng& rng);
  // The weight with which Attempt takes disk p (see loose_preference), in (0, 1], at density
  // `density` (the whole packing's: a tiled run passes it to its copies).
  double SelectionWeight(const Packing& packing, int32_t p, double density) const;

 private:
  NeighborRepellerInjection(VoidCornerFinder finder, VoidDiameterInjection fallback,
                            const NeighborRepellerInjectionOptions& options)
      : finder_(std::move(finder)), fallback_(std::move(fallback)), options_(options) {}
  static constexpr int kMaxDraws = 4096;  // then the last drawn disk, whatever its weight
  // Puts every moved disk back (latest first) and removes the added ones.
  void Undo(Packing& packing);

  VoidCornerFinder finder_;
  VoidDiameterInjection fallback_;  // phase I, applied to p when no neighbour opened a gap
  NeighborRepellerInjectionOptions options_;
  LocalVoid void_;                                 // scratch
  std::vector<int32_t> neighbours_;                // scratch
  std::vector<std::pair<int32_t, Point2>> moves_;  // (disk, stored position before the move)
  std::vector<int32_t> added_;                     // scratch
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_PHASES_INJECT_NEIGHBOR_REPELLER_H_

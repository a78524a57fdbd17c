// Phase III of density-decreasing tuning: crystal-growth ejection (paper section 3). A crystal of
// frozen disks grows as the sparsest maximal lattice, the triangular lattice of side sqrt(3) r:
// frozen disks act with the dilated radius sqrt(3) r, and the crossings of their dilated circles
// are the attractor points where the next lattice disks belong. A mobile disk q that covers an
// attractor a (|q - a| <= r) moves there; the mobile disks that then hold a strictly inside are
// removed, the void they and q's old disk leave is refilled at its corners as void-diameter
// injection does, q is frozen and the crossings of its dilated circle with its frozen neighbours'
// become new attractors. A mobile disk that covers no attractor takes a neighbour-attractor
// ejection attempt in which neighbours keep outside the frozen disks' dilated circles. The first
// two crystal disks are made from a random disk and the neighbour nearest to sqrt(3) r from it.
//
// The crystal (frozen flags, attractors) lives in this object across attempts and follows
// Packing::Remove's swap-remove. It is a hint only: every move is checked against the packing, so
// the packing stays conflict-free and maximal whatever the crystal holds, and a packing whose size
// changed behind the phase's back (another phase ran) starts a new crystal. Uniform radii only.
#ifndef DISKTUNE_SERVER_ENGINE_EJECT_CRYSTAL_GROWTH_H_
#define DISKTUNE_SERVER_ENGINE_EJECT_CRYSTAL_GROWTH_H_

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "server/engine/background_grid.h"
#include "server/engine/eject_neighbor_attractor.h"
#include "server/engine/packing.h"
#include "server/engine/tuning_random.h"
#include "server/engine/void_corners.h"

namespace disktune {

struct CrystalGrowthEjectionOptions {
  // Fraction of attempts that start from a random attractor (and the nearest mobile disk covering
  // it) rather than from a random disk: the crystal's front is small, so growth is aimed at it.
  double attractor_pick_fraction = 0.5;
  // Attaching q to an attractor may inject at most this many disks more than it removes. Measured
  // on an r = 0.025 torus after phase II: 0 keeps the density from rising but the crystal barely
  // grows (4-8 frozen disks in 2000 attempts); 8 grows it (300+ frozen) but the corner refill
  // floods the front and the density climbs to 0.84. A sparse refill is still to be written.
  int max_net_injected = 0;
  // A safeguard on the disks injected to refill one void.
  int max_new_disks = 16;
};

class CrystalGrowthEjection {
 public:
  // FAILED_PRECONDITION for variable radii or a torus smaller than 8 r; INVALID_ARGUMENT for bad
  // options.
  static absl::StatusOr<CrystalGrowthEjection> Create(
      const Packing& packing, const CrystalGrowthEjectionOptions& options = {});

  // One attempt. The packing must be conflict-free and maximal; it is so again afterwards.
  PhaseAttempt Attempt(Packing& packing, TuningRng& rng);

  // The crystal, for tests and figures.
  int64_t frozen_count() const;
  bool frozen(int32_t i) const {
    return i >= 0 && static_cast<size_t>(i) < frozen_.size() && frozen_[i];
  }
  const std::vector<Point2>& attractors() const { return attractors_; }

 private:
  CrystalGrowthEjection(VoidCornerFinder finder, NeighborAttractorEjection attractor,
                        const Packing& packing, const CrystalGrowthEjectionOptions& options);

  // Starts a new crystal when the packing's size changed behind the phase's back.
  void Sync(const Packing& packing);
  // Moves mobile disk q to the stored point a, removing the mobile disks that hold a and refilling
  // the void; freezes q. False (packing unchanged) when a is not acceptable.
  bool Attach(Packing& packing, int32_t q, Point2 a, TuningRng& rng, PhaseAttempt* outcome);
  // Makes the first two crystal disks.
  PhaseAttempt Seed(Packing& packing, TuningRng& rng);
  // Swap-removes disk i from the packing and the frozen flags alike.
  void RemoveDisk(Packing& packing, int32_t i);
  void AddAttractor(Point2 a);
  void RemoveAttractor(int32_t k);
  // Adds the crossings of q's dilated circle with its frozen neighbours' as attractors.
  void AddAttractorsAround(const Packing& packing, int32_t q);
  // False when a frozen disk other than `self` lies within the dilated radius of x.
  bool FarFromCrystal(const Packing& packing, Point2 x, int32_t self) const;

  VoidCornerFinder finder_;
  NeighborAttractorEjection attractor_;
  CrystalGrowthEjectionOptions options_;
  double r_ = 0;
  double dilated_ = 0;           // sqrt(3) r
  std::vector<uint8_t> frozen_;  // by packing index
  int64_t frozen_count_ = 0;
  std::vector<Point2> attractors_;  // stored positions, dense ids
  BackgroundGrid attractor_grid_;
  LocalVoid void_;                // scratch
  std::vector<int32_t> set_;      // scratch: q and the disks it displaces
  std::vector<Point2> injected_;  // scratch: local centres to inject
  std::vector<LocalDisk> injected_disks_;
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_EJECT_CRYSTAL_GROWTH_H_

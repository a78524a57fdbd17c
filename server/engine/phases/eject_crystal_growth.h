// Phase III of density-decreasing tuning: crystal-growth ejection (paper section 3). A crystal of
// frozen disks grows as the sparsest maximal lattice, the triangular lattice of side sqrt(3) r,
// in which every disk's Voronoi cell is a hexagon of circumradius r that it covers exactly.
//
// The crystal starts from one mobile disk frozen in place with a random lattice orientation; the
// six lattice neighbours of every frozen disk that lie at least sqrt(3) r from every frozen disk
// are its front sites (the attractors: crossings of the frozen disks' dilated sqrt(3) r circles).
// An attach takes a front site a: the mobile disks holding a strictly inside and the nearest one
// covering it leave (the set T), a disk takes a, and the void T leaves is covered again by as few
// disks as possible, placed greedily where they cover the most void corners (pair centres of two
// corners, a lattice neighbour of a, a disk's old position), preferring the position farthest
// from other disks. While that needs as many disks as T held, the mobile neighbour nearest the
// corners still open is enlisted into T (its old position is a candidate, so it may stay), up to
// a bound. The attach is applied only when the disk count does not rise; otherwise nothing
// changes and the site rests after a few failures. A share of the attempts runs a neighbour-
// attractor ejection on a random mobile disk with the frozen disks dilated to sqrt(3) r, which
// thins the mobile region ahead of the front. New disks that land on a lattice neighbour of a
// freeze with it. When the front is used up, rested sites are retried; when a retry round grew
// nothing, a new crystal starts among disks far from the crystal.
//
// The crystal (frozen flags and positions, sites) lives in this object across attempts and
// follows Packing::Remove's swap-remove. It is a hint only: every change is checked against the
// packing, so the packing stays conflict-free and maximal whatever the crystal holds, and a
// packing whose size changed behind the phase's back (another phase ran) starts a new crystal.
// Uniform radii only.
#ifndef DISKTUNE_SERVER_ENGINE_PHASES_EJECT_CRYSTAL_GROWTH_H_
#define DISKTUNE_SERVER_ENGINE_PHASES_EJECT_CRYSTAL_GROWTH_H_

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "server/engine/geometry/background_grid.h"
#include "server/engine/packing/packing.h"
#include "server/engine/phases/eject_neighbor_attractor.h"
#include "server/engine/phases/tuning_random.h"
#include "server/engine/phases/void_corners.h"

namespace disktune {

struct CrystalGrowthEjectionOptions {
  // Share of the attempts that run a neighbour-attractor ejection on a random mobile disk (frozen
  // disks dilated) instead of an attach at the front. In [0, 1).
  double attractor_share = 0.25;
  // Mobile neighbours one attach may enlist to cover its void without a net new disk.
  int max_enlisted = 5;
  // Failed attaches after which a front site rests until the front runs dry.
  int max_site_failures = 3;
  // Front sites drawn per attach; the one with the most frozen lattice neighbours is taken, which
  // keeps the front compact.
  int site_draws = 3;
  // A safeguard on the disks placed to cover one void.
  int max_new_disks = 16;
  // Later crystals continue the first one's lattice (its orientation and phase, extended over
  // the domain) instead of taking a random orientation: where two grains meet they are then the
  // same lattice and merge without the disordered strip a grain boundary leaves.
  bool one_lattice = true;
  // On the torus, grow the lattice the torus holds a whole number of times that is sparsest yet
  // maximal (rows of n_x disks, an even number n_y of rows, each lattice triangle within r of its
  // corners) instead of the side-sqrt(3) r lattice, which does not close around a torus and
  // leaves a seam of disorder where the crystal meets itself. At r = 0.01 on the unit torus
  // that lattice (57 x 68) has density 0.3044 against the limit 0.3023.
  bool commensurate_lattice = true;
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
  int64_t frozen_count() const { return frozen_count_; }
  bool frozen(int32_t i) const {
    return i >= 0 && static_cast<size_t>(i) < frozen_.size() && frozen_[i];
  }
  // The shortest distance between two sites of the crystal's lattice: sqrt(3) r, or a little
  // less for the commensurate lattice.
  double lattice_spacing() const { return lattice_; }
  // Front sites waiting for an attach (resting ones included).
  size_t attractor_count() const { return sites_.size() + resting_.size(); }

 private:
  struct Site {
    Point2 position;   // stored
    double angle = 0;  // lattice orientation of the crystal it belongs to
    int32_t failures = 0;
  };

  CrystalGrowthEjection(VoidCornerFinder finder, NeighborAttractorEjection attractor,
                        const Packing& packing, const CrystalGrowthEjectionOptions& options);

  // Starts over when the packing's size changed behind the phase's back.
  void Sync(const Packing& packing);
  bool IsFrozen(const Packing& packing, int32_t i) const;
  void Freeze(const Packing& packing, int32_t i, double angle);
  // Swap-removes disk i from the packing and the crystal records alike.
  void RemoveDisk(Packing& packing, int32_t i);
  // Adds frozen disk i's free lattice neighbours as front sites.
  void AddSitesAround(const Packing& packing, int32_t i);
  // True when no frozen disk lies closer than the lattice side to x.
  bool SiteFree(const Packing& packing, Point2 x) const;
  int FrozenNeighbours(const Packing& packing, Point2 x) const;
  void EraseSite(int32_t k);

  PhaseAttempt Grow(Packing& packing, TuningRng& rng);
  PhaseAttempt Seed(Packing& packing, TuningRng& rng);
  PhaseAttempt ThinMobile(Packing& packing, TuningRng& rng);
  // Attaches a disk at front site a (see the file comment); false with the packing unchanged.
  bool Attach(Packing& packing, Point2 a, double angle, PhaseAttempt* outcome);
  // Covers the void of set_ (with a's disk remaining) by at most |set_| - 1 disks in placed_;
  // false when that fails (void_.corners then holds what is still open).
  bool CoverVoid(const Packing& packing, Point2 a_local, double angle);
  // The best position for the next covering disk, by corners covered then clearance.
  bool BestCandidate(const Packing& packing, Point2 a_local, double angle, Point2* out,
                     bool* on_lattice);

  VoidCornerFinder finder_;
  NeighborAttractorEjection attractor_;
  CrystalGrowthEjectionOptions options_;
  double r_ = 0;
  double lattice_ = 0;             // sqrt(3) r
  std::vector<uint8_t> frozen_;    // by packing index
  std::vector<Point2> frozen_at_;  // where each frozen disk froze
  std::vector<double> angle_;      // lattice orientation of each frozen disk's crystal
  int64_t frozen_count_ = 0;
  std::vector<Site> sites_;  // the front, dense ids in site_grid_
  std::vector<Site> resting_;
  BackgroundGrid site_grid_;
  int64_t grown_since_retry_ = 0;
  // Step k (0..5, counter-clockwise) from a lattice site to its neighbour, for a crystal of the
  // given orientation (ignored for the commensurate lattice, which has one).
  Vector2 Step(double angle, int k) const;
  bool commensurate_ = false;
  Vector2 steps_[6];
  // The first crystal's lattice (one_lattice): a site and the orientation.
  bool has_lattice_ = false;
  Point2 lattice_origin_;
  double lattice_angle_ = 0;
  // The site of that lattice nearest x (minimum image on the torus).
  Point2 NearestLatticeSite(const Packing& packing, Point2 x) const;
  // Scratch.
  LocalVoid void_;
  std::vector<int32_t> set_;
  std::vector<Point2> placed_;  // local positions of the covering disks
  std::vector<uint8_t> placed_lattice_;
  std::vector<Point2> candidates_;
  std::vector<uint8_t> candidate_lattice_;
  std::vector<double> clearance_;
  std::vector<uint64_t> cover_;
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_PHASES_EJECT_CRYSTAL_GROWTH_H_

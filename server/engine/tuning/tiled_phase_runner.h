// Runs a local tuning phase on many parts of a packing at once (domain decomposition, as parallel
// Poisson-disk samplers do with their phase groups of cells). The domain is cut into square tiles
// of side >= 64 r_max in four groups by the parity of their column and row, so that two tiles of
// one group are a whole tile apart. Each tile of a group is tuned in a private copy of its
// neighbourhood, on any thread, with its own random stream; then the copies' changes are written
// back in tile order. An attempt on a disk of a tile reads the packing within 5 r_max and changes
// it within 4 r_max (tuning_phase.h), so the tiles of a group never see each other's work: every
// attempt is one the serial phase could have made, the packing stays conflict-free and maximal,
// and the result is the same for any number of threads. Each thread's copy keeps a background grid
// of the whole domain (4 bytes a cell, about 5.6 bytes a disk), so that refilling it allocates
// nothing.
#ifndef DISKTUNE_SERVER_ENGINE_TUNING_TILED_PHASE_RUNNER_H_
#define DISKTUNE_SERVER_ENGINE_TUNING_TILED_PHASE_RUNNER_H_

#include <cstdint>
#include <memory>
#include <vector>

#include "absl/status/statusor.h"
#include "server/engine/base/run_control.h"
#include "server/engine/packing/packing.h"
#include "server/engine/phases/change_counts.h"
#include "server/engine/tuning/tuning_phase.h"

namespace disktune {

struct TiledRunOptions {
  // Worker threads; 0: one per hardware thread. The result does not depend on it.
  int threads = 0;
  // Tiles are at least this many r_max wide (>= 2 (kLocalReadReach + kLocalWriteReach), so that
  // a group's tiles stay apart). Each tile's copy reaches 6 r_max beyond it: at 64 the copies
  // hold 1.4 times the disks they tune (at 32, 1.9 times, and 10^6 disks tune 7% slower).
  double min_tile_side = 64;
};

// What the attempts of one tile group did.
struct TileGroupOutcome : ChangeCounts {
  bool stopped = false;  // the control said stop; some tiles made fewer attempts
};

class TiledPhaseRunner {
 public:
  // FAILED_PRECONDITION when the domain is too small for tiling to pay: fewer than 4 tiles
  // across either way (on the torus, tiles divide the side, an even number of them).
  static absl::StatusOr<TiledPhaseRunner> Create(const Packing& packing,
                                                 const TiledRunOptions& options = {});

  TiledPhaseRunner(TiledPhaseRunner&&) noexcept;
  TiledPhaseRunner& operator=(TiledPhaseRunner&&) noexcept;
  ~TiledPhaseRunner();

  double tile_side() const { return tile_side_; }
  int threads() const { return threads_; }

  // Runs `phase` (a local one) on the tiles of `group` (0 to 3) of the tiling whose corner tile
  // starts at `origin` (any point; its position modulo the tile side matters): about
  // attempts_per_disk * n_T attempts on each tile T holding n_T disks, each on a disk of T chosen
  // uniformly. `seed` fixes every tile's random stream. `packing` must be the one (domain and
  // sizing) given to Create, conflict-free and maximal; it stays so.
  TileGroupOutcome RunGroup(Packing& packing, TuningPhase phase, int group, Point2 origin,
                            double attempts_per_disk, uint64_t seed, const RunControl& control);
  // RunGroup in two steps: ComputeGroup tunes the tiles' copies and keeps their changes, reading
  // `packing` only (callers may let other readers in meanwhile); ApplyGroup writes them back to
  // the same, unchanged packing. Counts are ComputeGroup's.
  TileGroupOutcome ComputeGroup(const Packing& packing, TuningPhase phase, int group, Point2 origin,
                                double attempts_per_disk, uint64_t seed, const RunControl& control);
  void ApplyGroup(Packing& packing);

 private:
  struct Worker;
  struct TileResult;
  TiledPhaseRunner(int threads, double tile_side, int columns, int rows, double max_radius,
                   std::vector<std::unique_ptr<Worker>> workers);
  void RunTile(Worker& worker, const Packing& packing, TuningPhase phase, Point2 center,
               double attempts_per_disk, uint64_t seed, const RunControl& control,
               TileResult* out) const;

  int threads_ = 1;
  double tile_side_ = 0;
  int columns_ = 0, rows_ = 0;
  double max_radius_ = 0;
  std::vector<std::unique_ptr<Worker>> workers_;
  std::vector<TileResult> pending_;  // ComputeGroup's changes, until ApplyGroup
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_TUNING_TILED_PHASE_RUNNER_H_

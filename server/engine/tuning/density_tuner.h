// Tunes a packing's density to a target one disk at a time (paper sections 2 to 4): it runs the
// least aggressive phase that still makes progress towards the target, moves to the next phase
// when the current one stalls (measured over a window of attempts, not only at Table 2's
// levels), and stops at the target, when no phase progresses, at a budget, or when stopped.
// Every attempt leaves the packing conflict-free and maximal, so it may stop anywhere.
#ifndef DISKTUNE_SERVER_ENGINE_TUNING_DENSITY_TUNER_H_
#define DISKTUNE_SERVER_ENGINE_TUNING_DENSITY_TUNER_H_

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>

#include "absl/status/statusor.h"
#include "server/engine/base/run_control.h"
#include "server/engine/packing/packing.h"
#include "server/engine/phases/change_counts.h"
#include "server/engine/phases/tuning_random.h"
#include "server/engine/tuning/tiled_phase_runner.h"
#include "server/engine/tuning/tuning_phase.h"

namespace disktune {

// The lattice limits of a maximal packing (guide section 3): pi / (6 sqrt 3) and pi / (2 sqrt 3).
inline constexpr double kSparsestDensity = 0.30229989403903630;
inline constexpr double kDensestDensity = 0.90689968211710892;

struct TuningOptions {
  double target_density = 0;
  // Only this phase (in its own direction); unset: the automatic policy.
  std::optional<TuningPhase> phase;
  // Budgets; 0 means none.
  int64_t max_attempts = 0;
  int64_t max_changes = 0;
  std::chrono::nanoseconds max_duration{0};
  uint64_t seed = 0;
  // A phase has stalled when a window of max(stall_window_min, stall_window_per_disk * N)
  // attempts moves fewer than max(1, stall_progress_per_disk * N) disks towards the target.
  int64_t stall_window_min = 2000;
  double stall_window_per_disk = 1.0;
  double stall_progress_per_disk = 0.0005;
  // Crystal growth first builds a lattice front before it ejects (or injects) net disks: its
  // windows are this many times longer, so that it is not judged stalled while it starts.
  double crystal_window_factor = 8.0;
  // Automatic policy: the first injection phase (void-diameter) hands over to the next one as
  // soon as it adds fewer than `handover_yield` disks per attempt over a window of
  // max(stall_window_min, handover_window_per_disk * N) attempts. Phase I needs ~20 attempts a
  // disk near its saturation (0.75) while phase II, ten times dearer per attempt, still adds
  // about one disk in four attempts there. Handing over at 0.3 (near density 0.59) reaches 0.75
  // from MPS at 10^6 disks in 8.3 s against 9.0 s at 0.1 (and 10^5 disks equally fast). 0 turns
  // the rule off.
  double handover_yield = 0.3;
  double handover_window_per_disk = 0.125;
  // The same for ejection: void-diameter ejection hands over to neighbour-attractor ejection when
  // it removes fewer than `eject_handover_yield` disks per attempt (measured over the same
  // window). Near its saturation (0.42) phase I needs over 40 attempts a disk while phase II,
  // about four times dearer per attempt, needs about 12. 0 turns the rule off.
  double eject_handover_yield = 0.05;
  // Tiled runs (tiled_phase_runner.h): on packings at least 256 r_max across, the local phases
  // (all but crystal growth) run in tile groups of about this many attempts a disk of the group,
  // on `threads` threads (0: one per hardware thread), while the target is farther than twice
  // what a group changes; then one attempt at a time, to stop within one disk. The result depends
  // on neither the thread count nor the time slices. 0 turns tiling off.
  // A group of 0.1 attempts a disk of it takes about 0.5 s at 10^6 disks on two threads; 0.05
  // halves that and tunes 7% slower (each group copies its tiles' neighbourhoods).
  double tile_attempts_per_disk = 0.1;
  int threads = 0;
};

enum class TuningStop {
  kTargetReached,
  kSaturated,
  kBudgetExhausted,
  kCancelled,
  kDeadlineExceeded
};
std::string_view TuningStopName(TuningStop stop);

struct TuningProgress : ChangeCounts {
  TuningPhase phase = TuningPhase::kInjectVoidDiameter;
  int64_t disk_count = 0;
  double density = 0;
  double elapsed_seconds = 0;
};

struct TuningResult {
  TuningStop stop = TuningStop::kTargetReached;
  TuningProgress progress;
};

class DensityTuner {
 public:
  // INVALID_ARGUMENT for a target outside [kSparsestDensity, kDensestDensity] or negative budgets;
  // UNIMPLEMENTED when `options.phase` names a phase this build lacks; FAILED_PRECONDITION when no
  // phase suits the packing.
  static absl::StatusOr<DensityTuner> Create(const Packing& packing, const TuningOptions& options);

  DensityTuner(DensityTuner&&) noexcept;
  DensityTuner& operator=(DensityTuner&&) noexcept;
  ~DensityTuner();

  // Runs until a stop or until `slice_end`, whichever is first: a result when it stopped, nullopt
  // when only the slice ended (call again; the service releases its lock between slices). The
  // packing must be the one given to Create, unchanged by others in between.
  std::optional<TuningResult> Run(Packing& packing, const RunControl& control,
                                  RunControl::Clock::time_point slice_end);
  // Runs to a stop.
  TuningResult RunToStop(Packing& packing, const RunControl& control);

  // Whether Run's next step is a tile group (started, not stopping, tiling on for this phase).
  bool NextStepIsTiledGroup(const Packing& packing) const;
  // When it is, tunes that group's tiles now from `packing`, reading it only, so that a caller
  // may hold a shared lock meanwhile; the next Run call, on the same unchanged packing, writes the
  // changes back as its first step. The same packings as Run alone. False when the next step is
  // not a tile group (nothing done).
  bool PrepareTiledGroup(const Packing& packing, const RunControl& control);

  const TuningProgress& progress() const { return progress_; }
  // The density difference that counts as reaching the target: one disk's worth.
  double tolerance() const { return tolerance_; }
  // Whether the local phases run in tile groups (see TuningOptions::tile_attempts_per_disk).
  bool tiled() const { return tiles_ != nullptr; }

 private:
  struct Phases;
  DensityTuner(const TuningOptions& options, std::unique_ptr<Phases> phases, double tolerance,
               std::unique_ptr<TiledPhaseRunner> tiles);
  // The attempts a disk for the next tile group, or 0 for one attempt at a time.
  double TiledAttemptsPerDisk(const Packing& packing, const PhaseOperation& phase) const;
  // The next group's number, tiling origin (a new one every four groups) and seed, drawn from rng_.
  void DrawGroup(const Packing& packing, int* group, uint64_t* seed);
  // Picks the phase for the current density, or nullopt when none can progress.
  bool SelectPhase(const Packing& packing);
  // Starts list[stage_] of the current direction: its stall and hand-over windows begin now.
  void EnterStage(const Packing& packing);

  TuningOptions options_;
  std::unique_ptr<Phases> phases_;
  double tolerance_ = 0;
  TuningRng rng_;
  TuningProgress progress_;
  RunControl::Clock::time_point start_;
  bool started_ = false;
  int direction_ = 0;  // +1 injecting, -1 ejecting
  int stage_ = 0;      // index into the direction's phases
  int flips_ = 0;      // direction changes after overshooting
  int64_t window_attempts_ = 0;
  int64_t window_start_disks_ = 0;
  int64_t yield_attempts_ = 0;  // the handover window (see TuningOptions::handover_yield)
  int64_t yield_start_disks_ = 0;
  // Tiled runs: null when the packing is too small or tiling is off.
  std::unique_ptr<TiledPhaseRunner> tiles_;
  int64_t tile_groups_ = 0;  // groups run; a new tiling origin every four
  Point2 tile_origin_;
  double tile_yield_ = 1;  // disks gained (or lost) an attempt in the last group; 1 at first
  // A group PrepareTiledGroup computed, for Run to write back.
  bool prepared_ = false;
  TileGroupOutcome prepared_outcome_;
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_TUNING_DENSITY_TUNER_H_

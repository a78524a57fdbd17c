#include "server/engine/tuning/density_tuner.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

#include "absl/strings/str_cat.h"
#include "server/engine/base/status_macros.h"
#include "server/engine/tuning/run_budget.h"

namespace disktune {

// The phases this build has, by direction, in order of aggressiveness; missing ones are skipped.
struct DensityTuner::Phases {
  std::vector<std::pair<TuningPhase, std::unique_ptr<PhaseOperation>>> inject, eject;
};

std::string_view TuningStopName(TuningStop stop) {
  switch (stop) {
    case TuningStop::kTargetReached:
      return "target_reached";
    case TuningStop::kSaturated:
      return "saturated";
    case TuningStop::kBudgetExhausted:
      return "budget";
    case TuningStop::kCancelled:
      return "cancelled";
    case TuningStop::kDeadlineExceeded:
      return "deadline";
  }
  return "unknown";
}

absl::StatusOr<DensityTuner> DensityTuner::Create(const Packing& packing,
                                                  const TuningOptions& options) {
  if (!(options.target_density >= kSparsestDensity && options.target_density <= kDensestDensity)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "target density ", options.target_density, " is outside the maximal-packing range [",
        kSparsestDensity, ", ", kDensestDensity, "] (the sparse and dense triangular lattices)"));
  }
  if (!(options.crystal_window_factor >= 1)) {
    return absl::InvalidArgumentError("crystal_window_factor must be >= 1");
  }
  if (!(options.handover_yield >= 0) || !(options.handover_window_per_disk >= 0) ||
      !(options.eject_handover_yield >= 0)) {
    return absl::InvalidArgumentError(
        "handover_yield, eject_handover_yield and handover_window_per_disk must be >= 0 (0 turns "
        "the handover off)");
  }
  if (!(options.tile_attempts_per_disk >= 0) || options.threads < 0) {
    return absl::InvalidArgumentError(
        "tile_attempts_per_disk and threads must be >= 0 (0 turns tiling off / one per hardware "
        "thread)");
  }
  RETURN_IF_ERROR(CheckBudgets(options));
  if (packing.empty()) return absl::FailedPreconditionError("the packing has no disks to tune");
  if (options.phase.has_value()) {
    const bool up = options.target_density > packing.density();
    if (up != Injects(*options.phase)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "the phase ", std::string(PhaseName(*options.phase)), (up ? " lowers" : " raises"),
          " the density, but the target ", options.target_density, " is ", (up ? "above" : "below"),
          " the current ", packing.density()));
    }
  }
  auto phases = std::make_unique<Phases>();
  absl::Status first_error = absl::OkStatus();
  for (const TuningPhase phase : {kInjectionPhases[0], kInjectionPhases[1], kInjectionPhases[2],
                                  kEjectionPhases[0], kEjectionPhases[1], kEjectionPhases[2]}) {
    if (options.phase.has_value() && *options.phase != phase) continue;
    auto op = MakePhaseOperation(phase, packing);
    if (!op.ok()) {
      if (options.phase.has_value()) return op.status();
      if (first_error.ok() && op.status().code() != absl::StatusCode::kUnimplemented) {
        first_error = op.status();
      }
      continue;
    }
    (Injects(phase) ? phases->inject : phases->eject).emplace_back(phase, *std::move(op));
  }
  if (phases->inject.empty() && phases->eject.empty()) {
    return first_error.ok() ? absl::FailedPreconditionError("no tuning phase suits this packing")
                            : first_error;
  }
  // One disk's worth of density: pi r^2 / 4 / area with the mean r^2 of the packing.
  const double mean_r2 = packing.density() * 4 * packing.domain().area() / std::numbers::pi /
                         static_cast<double>(packing.size());
  const double tolerance = std::numbers::pi * mean_r2 / 4 / packing.domain().area();
  std::unique_ptr<TiledPhaseRunner> tiles;
  if (options.tile_attempts_per_disk > 0) {
    TiledRunOptions tiling;
    tiling.threads = options.threads;
    auto runner = TiledPhaseRunner::Create(packing, tiling);
    if (runner.ok()) {
      tiles = std::make_unique<TiledPhaseRunner>(*std::move(runner));
    } else if (runner.status().code() != absl::StatusCode::kFailedPrecondition) {
      return runner.status();
    }  // else too small to tile: one attempt at a time
  }
  return DensityTuner(options, std::move(phases), tolerance, std::move(tiles));
}

DensityTuner::DensityTuner(const TuningOptions& options, std::unique_ptr<Phases> phases,
                           double tolerance, std::unique_ptr<TiledPhaseRunner> tiles)
    : options_(options),
      phases_(std::move(phases)),
      tolerance_(tolerance),
      rng_(options.seed),
      tiles_(std::move(tiles)) {}
DensityTuner::DensityTuner(DensityTuner&&) noexcept = default;
DensityTuner& DensityTuner::operator=(DensityTuner&&) noexcept = default;
DensityTuner::~DensityTuner() = default;

bool DensityTuner::SelectPhase(const Packing& packing) {
  const double gap = options_.target_density - packing.density();
  const int direction = gap > 0 ? 1 : -1;
  if (direction != direction_) {
    // A new direction starts gently again; after overshooting, the first phase is the fine one.
    if (direction_ != 0) ++flips_;
    direction_ = direction;
    stage_ = 0;
  }
  const auto& list = direction_ > 0 ? phases_->inject : phases_->eject;
  if (stage_ >= static_cast<int>(list.size())) return false;
  EnterStage(packing);
  return true;
}

void DensityTuner::EnterStage(const Packing& packing) {
  const auto& list = direction_ > 0 ? phases_->inject : phases_->eject;
  progress_.phase = list[stage_].first;
  tile_yield_ = 1;
  window_attempts_ = 0;
  window_start_disks_ = packing.size();
  yield_attempts_ = 0;
  yield_start_disks_ = packing.size();
}

double DensityTuner::TiledAttemptsPerDisk(const Packing& packing,
                                          const PhaseOperation& phase) const {
  if (tiles_ == nullptr || !phase.local()) return 0;
  const double per_disk = options_.tile_attempts_per_disk;
  // A group holds about a quarter of the disks.
  const double group_attempts = per_disk * static_cast<double>(packing.size()) / 4;
  const double gap_disks = std::abs(options_.target_density - packing.density()) / tolerance_;
  // A smaller group while the target is near; one attempt at a time once it is nearer than an
  // eighth of a group's expected change.
  const double expected = std::max(tile_yield_, 0.0) * group_attempts;
  const double fraction = expected > 0 ? std::min(1.0, gap_disks / (2 * expected)) : 1.0;
  if (fraction < 0.125) return 0;
  // Budgets stop between attempts: keep the last stretch serial. A group cannot make more attempts
  // than per_disk * fraction * N (a polygon's group may hold more than a quarter of the disks), and
  // an attempt changes a few disks (16 is far above the measured mean).
  const double most_attempts = per_disk * fraction * static_cast<double>(packing.size());
  if (options_.max_attempts > 0 &&
      static_cast<double>(options_.max_attempts - progress_.attempts) < most_attempts) {
    return 0;
  }
  if (options_.max_changes > 0 &&
      static_cast<double>(options_.max_changes - progress_.changes()) < 16 * most_attempts) {
    return 0;
  }
  return per_disk * fraction;
}

std::optional<TuningResult> DensityTuner::Run(Packing& packing, const RunControl& control,
                                              RunControl::Clock::time_point slice_end) {
  const auto now = RunControl::Clock::now;
  if (!started_) {
    started_ = true;
    start_ = now();
    if (!SelectPhase(packing)) stage_ = 1 << 20;
  }
  auto finish = [&](TuningStop stop) {
    SetRunFigures(packing.size(), packing.density(), start_, now(), &progress_);
    return TuningResult{stop, progress_};
  };
  // Window sizes follow the disk count at each window's start, never this call's: where a slice
  // ends must not change where the phases switch (the service slices by the clock).
  auto window_for = [&](int64_t disks, double per_disk) {
    return std::max<int64_t>(options_.stall_window_min,
                             static_cast<int64_t>(per_disk * static_cast<double>(disks)));
  };
  int since_check = 0;  // attempts since the last look at the clock and the control
  for (int64_t k = 0;; ++k) {
    const double gap = options_.target_density - packing.density();
    if (std::abs(gap) <= tolerance_) return finish(TuningStop::kTargetReached);
    // Overshot: turn round with the gentlest phase of the other direction, a few times at most.
    if ((gap > 0) != (direction_ > 0)) {
      if (flips_ >= 4 || options_.phase.has_value()) return finish(TuningStop::kTargetReached);
      if (!SelectPhase(packing)) return finish(TuningStop::kSaturated);
    }
    const auto& list = direction_ > 0 ? phases_->inject : phases_->eject;
    if (stage_ >= static_cast<int>(list.size())) return finish(TuningStop::kSaturated);
    RunControl::Clock::time_point t;
    const RunCheck check = CheckBeforeAttempt(options_, progress_, control, start_, slice_end, k,
                                              /*look_at_clock=*/since_check == 0, &t);
    if (check == RunCheck::kSliceEnded) {
      return EndSlice(packing.size(), packing.density(), start_, t, &progress_);
    }
    if (check != RunCheck::kGoOn) return finish(StopFor<TuningStop>(check));
    PhaseOperation& operation = *list[stage_].second;
    const double tiled = TiledAttemptsPerDisk(packing, operation);
    int64_t attempts = 1;
    if (tiled > 0) {
      const int64_t before = packing.size();
      TileGroupOutcome g;
      if (prepared_) {
        // PrepareTiledGroup computed this very group from this state.
        tiles_->ApplyGroup(packing);
        g = prepared_outcome_;
        prepared_ = false;
      } else {
        int group = 0;
        uint64_t seed = 0;
        DrawGroup(packing, &group, &seed);
        g = tiles_->RunGroup(packing, list[stage_].first, group, tile_origin_, tiled, seed,
                             control);
      }
      attempts = g.attempts;
      progress_ += static_cast<const ChangeCounts&>(g);
      tile_yield_ = attempts > 0 ? static_cast<double>(direction_ * (packing.size() - before)) /
                                       static_cast<double>(attempts)
                                 : 0;
      since_check = 0;                    // look at the clock after every group
      if (attempts == 0) tiles_.reset();  // no tile holds a disk: one attempt at a time
    } else {
      prepared_ = false;  // not reached: a prepared group is always the next step
      progress_ += operation.Attempt(packing, rng_);
      since_check = (since_check + 1) & 255;
    }
    window_attempts_ += attempts;
    yield_attempts_ += attempts;
    if (yield_attempts_ >= window_for(yield_start_disks_, options_.handover_window_per_disk)) {
      // The handover: phase I still progresses but phase II progresses faster from here.
      const double yield = static_cast<double>(packing.size() - yield_start_disks_) /
                           static_cast<double>(yield_attempts_);
      // Only from void-diameter to neighbour-repeller (or -attractor), which keep randomness;
      // never straight to crystal growth (variable radii have phases I and II only).
      const bool to_phase_two =
          stage_ == 0 && !options_.phase.has_value() && list.size() > 1 &&
          ((direction_ > 0 && list[0].first == TuningPhase::kInjectVoidDiameter &&
            list[1].first == TuningPhase::kInjectNeighborRepeller &&
            yield < options_.handover_yield) ||
           (direction_ < 0 && list[0].first == TuningPhase::kEjectVoidDiameter &&
            list[1].first == TuningPhase::kEjectNeighborAttractor &&
            -yield < options_.eject_handover_yield));
      if (to_phase_two) {
        ++stage_;
        EnterStage(packing);
      } else {
        yield_attempts_ = 0;
        yield_start_disks_ = packing.size();
      }
    }
    const bool crystal = progress_.phase == TuningPhase::kInjectCrystalGrowth ||
                         progress_.phase == TuningPhase::kEjectCrystalGrowth;
    const double stretch = crystal ? options_.crystal_window_factor : 1.0;
    if (static_cast<double>(window_attempts_) >=
        stretch *
            static_cast<double>(window_for(window_start_disks_, options_.stall_window_per_disk))) {
      const int64_t moved_towards = direction_ * (packing.size() - window_start_disks_);
      const double needed = std::max(
          1.0, options_.stall_progress_per_disk * static_cast<double>(window_start_disks_));
      if (static_cast<double>(moved_towards) < needed) {
        // Stalled: the next, more aggressive phase (or saturation when there is none).
        ++stage_;
        if (stage_ >= static_cast<int>(list.size()) || options_.phase.has_value()) {
          return finish(TuningStop::kSaturated);
        }
        EnterStage(packing);  // its yield window no longer matters: only stage 0 hands over
      } else {
        window_attempts_ = 0;
        window_start_disks_ = packing.size();
      }
    }
  }
}

void DensityTuner::DrawGroup(const Packing& packing, int* group, uint64_t* seed) {
  if (tile_groups_ % 4 == 0) {
    const Box2 box = packing.domain().bounding_box();
    const double side = tiles_->tile_side();
    tile_origin_ = {box.lo.x + side * UniformUnit(rng_), box.lo.y + side * UniformUnit(rng_)};
  }
  *group = static_cast<int>(tile_groups_++ % 4);
  *seed = rng_();
}

bool DensityTuner::NextStepIsTiledGroup(const Packing& packing) const {
  // Run's checks before a step, without their effects: any of them stops or turns round first.
  if (!started_ || tiles_ == nullptr) return false;
  if (prepared_) return true;
  const double gap = options_.target_density - packing.density();
  if (std::abs(gap) <= tolerance_ || (gap > 0) != (direction_ > 0)) return false;
  const auto& list = direction_ > 0 ? phases_->inject : phases_->eject;
  if (stage_ >= static_cast<int>(list.size())) return false;
  if (CountBudgetSpent(options_, progress_)) return false;
  return TiledAttemptsPerDisk(packing, *list[stage_].second) > 0;
}

bool DensityTuner::PrepareTiledGroup(const Packing& packing, const RunControl& control) {
  if (prepared_) return true;
  if (!NextStepIsTiledGroup(packing) || control.ShouldStop()) return false;
  const auto& list = direction_ > 0 ? phases_->inject : phases_->eject;
  const double tiled = TiledAttemptsPerDisk(packing, *list[stage_].second);
  int group = 0;
  uint64_t seed = 0;
  DrawGroup(packing, &group, &seed);
  prepared_outcome_ =
      tiles_->ComputeGroup(packing, list[stage_].first, group, tile_origin_, tiled, seed, control);
  prepared_ = true;
  return true;
}

TuningResult DensityTuner::RunToStop(Packing& packing, const RunControl& control) {
  while (true) {
    if (auto r = Run(packing, control, RunControl::Clock::time_point::max())) return *r;
  }
}

}  // namespace disktune

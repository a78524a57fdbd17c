// The budgets and stops every tuner checks before its next attempt (DensityTuner, NonObtuseTuner
// and the two surface tuners), in one order: the attempt and change budgets, then cancellation
// or the deadline, the time budget and the end of the caller's time slice. The options types
// (TuningOptions, NonObtuseOptions) carry max_attempts, max_changes and max_duration, 0 meaning
// no budget; the progress types (TuningProgress, NonObtuseProgress) carry disk_count, density and
// elapsed_seconds.
#ifndef DISKTUNE_SERVER_ENGINE_TUNING_RUN_BUDGET_H_
#define DISKTUNE_SERVER_ENGINE_TUNING_RUN_BUDGET_H_

#include <chrono>
#include <cstdint>
#include <optional>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "server/engine/base/run_control.h"
#include "server/engine/phases/change_counts.h"

namespace disktune {

// What the checks before an attempt found.
enum class RunCheck { kGoOn, kBudgetExhausted, kCancelled, kDeadlineExceeded, kSliceEnded };

// INVALID_ARGUMENT for a negative budget.
template <typename Options>
absl::Status CheckBudgets(const Options& o) {
  if (o.max_attempts < 0 || o.max_changes < 0 || o.max_duration.count() < 0) {
    return absl::InvalidArgumentError("tuning budgets must be >= 0 (0 means no budget)");
  }
  return absl::OkStatus();
}

// Whether the attempt or the change budget is spent.
template <typename Options>
bool CountBudgetSpent(const Options& o, const ChangeCounts& done) {
  return (o.max_attempts > 0 && done.attempts >= o.max_attempts) ||
         (o.max_changes > 0 && done.changes() >= o.max_changes);
}

// The checks before attempt k (0 the first of this Run call) of a tuning started at `start`, with
// `done` made so far. The clock and the control are looked at only when `look_at_clock` (a tuner
// may look every few attempts: a clock read costs about a cheap attempt); the slice never ends
// before a call's first attempt, so that every call makes progress. *now gets the time read.
template <typename Options>
RunCheck CheckBeforeAttempt(const Options& o, const ChangeCounts& done, const RunControl& control,
                            RunControl::Clock::time_point start,
                            RunControl::Clock::time_point slice_end, int64_t k, bool look_at_clock,
                            RunControl::Clock::time_point* now) {
  if (CountBudgetSpent(o, done)) return RunCheck::kBudgetExhausted;
  if (!look_at_clock) return RunCheck::kGoOn;
  if (control.ShouldStop()) {
    return control.StopStatus().code() == absl::StatusCode::kCancelled
               ? RunCheck::kCancelled
               : RunCheck::kDeadlineExceeded;
  }
  *now = RunControl::Clock::now();
  if (o.max_duration.count() > 0 && *now - start >= o.max_duration) {
    return RunCheck::kBudgetExhausted;
  }
  if (k > 0 && *now >= slice_end) return RunCheck::kSliceEnded;
  return RunCheck::kGoOn;
}

// The stop (TuningStop, NonObtuseStop: they name these three alike) of a check that stops.
template <typename Stop>
Stop StopFor(RunCheck check) {
  switch (check) {
    case RunCheck::kCancelled:
      return Stop::kCancelled;
    case RunCheck::kDeadlineExceeded:
      return Stop::kDeadlineExceeded;
    default:
      return Stop::kBudgetExhausted;
  }
}

// The figures a tuner's progress carries whenever Run returns.
template <typename Progress>
void SetRunFigures(int64_t disk_count, double density, RunControl::Clock::time_point start,
                   RunControl::Clock::time_point now, Progress* progress) {
  progress->disk_count = disk_count;
  progress->density = density;
  progress->elapsed_seconds = std::chrono::duration<double>(now - start).count();
}

// The end of a slice: the figures set, and Run's "call again".
template <typename Progress>
std::nullopt_t EndSlice(int64_t disk_count, double density, RunControl::Clock::time_point start,
                        RunControl::Clock::time_point now, Progress* progress) {
  SetRunFigures(disk_count, density, start, now, progress);
  return std::nullopt;
}

// A tuner's RunToStop: run(slice_end), its Run, with no end to the slice until it stops.
template <typename Result, typename RunSlice>
absl::StatusOr<Result> RunSlicesToStop(RunSlice&& run) {
  for (;;) {
    absl::StatusOr<std::optional<Result>> result = run(RunControl::Clock::time_point::max());
    if (!result.ok()) return result.status();
    if (result->has_value()) return **std::move(result);
  }
}

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_TUNING_RUN_BUDGET_H_

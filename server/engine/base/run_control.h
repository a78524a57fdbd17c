// Deadlines, cancellation and progress for long engine work. The engine polls ShouldStop()
// between units of work and always leaves its data valid when it returns early.
#ifndef DISKTUNE_SERVER_ENGINE_BASE_RUN_CONTROL_H_
#define DISKTUNE_SERVER_ENGINE_BASE_RUN_CONTROL_H_

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string_view>

#include "absl/status/status.h"

namespace disktune {

struct Progress {
  std::string_view stage;  // "sampling", "verifying", a phase name, ...
  int64_t disk_count = 0;
  double fraction_done = 0;  // in [0, 1] where known, else 0
};

class RunControl {
 public:
  using Clock = std::chrono::steady_clock;

  // Never stops, reports nothing.
  RunControl() = default;
  RunControl(Clock::time_point deadline, const std::atomic<bool>* cancelled,
             std::function<void(const Progress&)> on_progress = {})
      : deadline_(deadline), cancelled_(cancelled), on_progress_(std::move(on_progress)) {}

  bool ShouldStop() const {
    return (cancelled_ != nullptr && cancelled_->load(std::memory_order_relaxed)) ||
           Clock::now() >= deadline_;
  }
  // ShouldStop() once every kPollSteps steps of a long loop (a clock read costs about as much as
  // a step of the cheap loops that call this).
  bool ShouldStopAt(int64_t step) const { return (step & (kPollSteps - 1)) == 0 && ShouldStop(); }
  static constexpr int64_t kPollSteps = int64_t{1} << 14;
  // Why ShouldStop() is true: CANCELLED or DEADLINE_EXCEEDED.
  absl::Status StopStatus() const {
    if (cancelled_ != nullptr && cancelled_->load(std::memory_order_relaxed)) {
      return absl::CancelledError("the call was cancelled");
    }
    return absl::DeadlineExceededError("the deadline passed before the work finished");
  }
  void Report(const Progress& p) const {
    if (on_progress_) on_progress_(p);
  }

 private:
  Clock::time_point deadline_ = Clock::time_point::max();
  const std::atomic<bool>* cancelled_ = nullptr;
  std::function<void(const Progress&)> on_progress_;
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_BASE_RUN_CONTROL_H_

#include "server/service/shared_verification.h"

#include <algorithm>
#include <chrono>
#include <utility>

namespace disktune {
namespace {

// How often a waiting reader checks whether its call has ended.
constexpr auto kStopPoll = std::chrono::milliseconds(10);

}  // namespace

absl::StatusOr<CachedStats> SharedVerification::AtLeast(int64_t revision, const VerifyFn& verify,
                                                        const StopFn& stop, bool yield) {
  using Clock = std::chrono::steady_clock;
  std::unique_lock<std::mutex> lock(mu_);
  while (true) {
    if (cached_.has_value() && cached_->revision >= revision) return *cached_;
    if (running_) {
      // The verification in flight may or may not cover `revision`; either way wait for it: if
      // it does not, this caller verifies next, so at most one verification runs.
      done_.wait_for(lock, kStopPoll);
    } else {
      const Clock::time_point ready = last_end_ + last_duration_;
      if (!yield || Clock::now() >= ready) break;
      done_.wait_until(lock, std::min(ready, Clock::now() + kStopPoll));
    }
    if (absl::Status s = stop(); !s.ok()) return s;
  }
  running_ = true;
  ++runs_;
  lock.unlock();
  const Clock::time_point start = Clock::now();
  absl::StatusOr<CachedStats> result = verify();
  lock.lock();
  last_end_ = Clock::now();
  last_duration_ = last_end_ - start;
  running_ = false;
  if (result.ok()) PutLocked(*result);
  done_.notify_all();
  return result;
}

void SharedVerification::Put(CachedStats stats) {
  const std::lock_guard<std::mutex> lock(mu_);
  PutLocked(std::move(stats));
}

void SharedVerification::PutLocked(CachedStats stats) {
  if (!cached_.has_value() || cached_->revision <= stats.revision) cached_ = std::move(stats);
}

std::optional<CachedStats> SharedVerification::Cached(int64_t revision) const {
  const std::lock_guard<std::mutex> lock(mu_);
  if (cached_.has_value() && cached_->revision == revision) return cached_;
  return std::nullopt;
}

int64_t SharedVerification::runs() const {
  const std::lock_guard<std::mutex> lock(mu_);
  return runs_;
}

}  // namespace disktune

#include "server/service/shared_verification.h"

#include <chrono>
#include <utility>

namespace disktune {
namespace {

// How often a waiting reader checks whether its call has ended.
constexpr auto kStopPoll = std::chrono::milliseconds(10);

}  // namespace

absl::StatusOr<CachedStats> SharedVerification::AtLeast(int64_t revision, const VerifyFn& verify,
                                                        const StopFn& stop) {
  std::unique_lock<std::mutex> lock(mu_);
  while (true) {
    if (cached_.has_value() && cached_->revision >= revision) return *cached_;
    if (!running_) break;
    // The verification in flight may or may not cover `revision`; either way wait for it: if it
    // does not, this caller verifies next, so at most one verification runs.
    done_.wait_for(lock, kStopPoll);
    if (absl::Status s = stop(); !s.ok()) return s;
  }
  running_ = true;
  ++runs_;
  lock.unlock();
  absl::StatusOr<CachedStats> result = verify();
  lock.lock();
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

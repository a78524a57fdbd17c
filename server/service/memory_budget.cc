#include "server/service/memory_budget.h"

#include <malloc.h>

#include <cmath>
#include <utility>

#include "absl/strings/str_format.h"

namespace disktune {

MemoryBudget::Reservation::Reservation(Reservation&& other) noexcept
    : budget_(std::exchange(other.budget_, nullptr)), bytes_(std::exchange(other.bytes_, 0)) {}

MemoryBudget::Reservation& MemoryBudget::Reservation::operator=(Reservation&& other) noexcept {
  if (this != &other) {
    Release();
    budget_ = std::exchange(other.budget_, nullptr);
    bytes_ = std::exchange(other.bytes_, 0);
  }
  return *this;
}

void MemoryBudget::Reservation::Resize(int64_t bytes) {
  if (budget_ == nullptr) return;
  budget_->Add(bytes - bytes_);
  bytes_ = bytes;
}

void MemoryBudget::Reservation::Release() {
  if (budget_ != nullptr) budget_->Add(-bytes_);
  budget_ = nullptr;
  bytes_ = 0;
}

absl::StatusOr<MemoryBudget::Reservation> MemoryBudget::Reserve(double estimated_bytes,
                                                                absl::string_view what) {
  const std::lock_guard<std::mutex> lock(mu_);
  const double free = static_cast<double>(limit_ - in_use_);
  if (!(estimated_bytes <= free)) {
    const bool never = !(estimated_bytes <= static_cast<double>(limit_));
    return absl::ResourceExhaustedError(absl::StrFormat(
        "%s needs an estimated %s of memory; this server's memory budget is %s (--max-memory-bytes "
        "%d) and %s of it is in use (sessions held and calls in flight)%s",
        what, FormatBytes(estimated_bytes), FormatBytes(static_cast<double>(limit_)), limit_,
        FormatBytes(static_cast<double>(in_use_)),
        never ? "; that is more than the whole budget: make the work smaller (a larger radius, a "
                "smaller domain or frequency)"
              : "; retry when other calls have finished, or delete sessions you no longer need"));
  }
  const auto bytes = static_cast<int64_t>(std::ceil(std::max(estimated_bytes, 0.0)));
  in_use_ += bytes;
  return Reservation(this, bytes);
}

int64_t MemoryBudget::in_use() const {
  const std::lock_guard<std::mutex> lock(mu_);
  return in_use_;
}

void MemoryBudget::Add(int64_t delta) {
  const std::lock_guard<std::mutex> lock(mu_);
  in_use_ += delta;
}

std::string FormatBytes(double bytes) {
  if (!std::isfinite(bytes)) return "an unbounded amount";
  if (bytes < 1e3) return absl::StrFormat("%.0f B", bytes);
  if (bytes < 1e6) return absl::StrFormat("%.3g kB", bytes / 1e3);
  if (bytes < 1e9) return absl::StrFormat("%.3g MB", bytes / 1e6);
  if (bytes < 1e12) return absl::StrFormat("%.3g GB", bytes / 1e9);
  return absl::StrFormat("%.3g TB", bytes / 1e12);
}

void ReleaseFreedMemory() { malloc_trim(0); }

}  // namespace disktune

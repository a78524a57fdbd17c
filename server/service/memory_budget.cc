#include "server/service/memory_budget.h"

#include <malloc.h>

#include <cmath>
#include <utility>

#include "absl/strings/str_format.h"

namespace disktune {

MemoryBudget::Reservation::Reservation(Reservation&& other) noexcept
    : budget_(std::exchange(other.budget_, nullptr)),
      tenant_(std::move(other.tenant_)),
      bytes_(std::exchange(other.bytes_, 0)) {}

MemoryBudget::Reservation& MemoryBudget::Reservation::operator=(Reservation&& other) noexcept {
  if (this != &other) {
    Release();
    budget_ = std::exchange(other.budget_, nullptr);
    tenant_ = std::move(other.tenant_);
    bytes_ = std::exchange(other.bytes_, 0);
  }
  return *this;
}

void MemoryBudget::Reservation::Resize(int64_t bytes) {
  if (budget_ == nullptr) return;
  budget_->Add(tenant_, bytes - bytes_);
  bytes_ = bytes;
}

void MemoryBudget::Reservation::Release() {
  if (budget_ != nullptr) budget_->Add(tenant_, -bytes_);
  budget_ = nullptr;
  bytes_ = 0;
}

absl::StatusOr<MemoryBudget::Reservation> MemoryBudget::Reserve(double estimated_bytes,
                                                                absl::string_view what,
                                                                const Tenant* tenant) {
  const std::lock_guard<std::mutex> lock(mu_);
  if (tenant != nullptr && tenant->quota.memory_share < 1) {
    const double share = tenant->quota.memory_share * static_cast<double>(limit_);
    const auto used = tenant_in_use_.find(tenant->name);
    const double held = used == tenant_in_use_.end() ? 0.0 : static_cast<double>(used->second);
    if (!(estimated_bytes <= share - held)) {
      return absl::ResourceExhaustedError(absl::StrFormat(
          "%s needs an estimated %s of memory; tenant %s may use %s of this server's memory "
          "(memory_share %g of %s) and %s of it is in use (its sessions and calls in flight); %s",
          what, FormatBytes(estimated_bytes), tenant->name, FormatBytes(share),
          tenant->quota.memory_share, FormatBytes(static_cast<double>(limit_)), FormatBytes(held),
          estimated_bytes <= share
              ? "retry when its other calls have finished, or delete sessions it no longer needs"
              : "that is more than the whole share: make the work smaller (a larger radius, a "
                "smaller domain or frequency)"));
    }
  }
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
  std::string name = tenant == nullptr ? std::string() : tenant->name;
  if (bytes != 0) tenant_in_use_[name] += bytes;
  return Reservation(this, std::move(name), bytes);
}

MemoryBudget::Reservation MemoryBudget::Hold(int64_t bytes, absl::string_view tenant) {
  Reservation held(this, std::string(tenant), 0);
  held.Resize(bytes);
  return held;
}

int64_t MemoryBudget::tenant_in_use(absl::string_view tenant) const {
  const std::lock_guard<std::mutex> lock(mu_);
  const auto it = tenant_in_use_.find(tenant);
  return it == tenant_in_use_.end() ? 0 : it->second;
}

int64_t MemoryBudget::in_use() const {
  const std::lock_guard<std::mutex> lock(mu_);
  return in_use_;
}

void MemoryBudget::Add(const std::string& tenant, int64_t delta) {
  const std::lock_guard<std::mutex> lock(mu_);
  in_use_ += delta;
  if (delta == 0) return;
  const auto it = tenant_in_use_.try_emplace(tenant, 0).first;
  it->second += delta;
  if (it->second == 0) tenant_in_use_.erase(it);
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

#include "server/service/call_control.h"

#include <algorithm>

namespace disktune {

SteadyClock::time_point SteadyDeadline(const grpc::ServerContext& context) {
  const auto deadline = context.deadline();
  const auto now = std::chrono::system_clock::now();
  // Infinite or absurdly far deadlines mean "none"; this also avoids overflow below.
  if (deadline >= now + std::chrono::hours(24 * 365)) return SteadyClock::time_point::max();
  return SteadyClock::now() +
         std::chrono::duration_cast<SteadyClock::duration>(std::max(deadline - now, {}));
}

double SecondsSince(SteadyClock::time_point start) {
  return std::chrono::duration<double>(SteadyClock::now() - start).count();
}

CallControl::CallControl(grpc::ServerContext* context, const std::atomic<bool>* aborting)
    : context_(context),
      aborting_(aborting),
      control_(SteadyDeadline(*context), &cancelled_, [this](const Progress&) { Poll(); }),
      watcher_([this] { Watch(); }) {}

CallControl::~CallControl() {
  {
    const std::lock_guard<std::mutex> lock(mu_);
    done_ = true;
  }
  cv_.notify_one();
  watcher_.join();
}

absl::Status CallControl::Explain(const absl::Status& status) const {
  if (status.code() == absl::StatusCode::kCancelled && aborting()) {
    return absl::UnavailableError(
        "the server is shutting down and stopped this call; nothing was stored; retry against a "
        "running server");
  }
  return status;
}

void CallControl::Poll() {
  if (context_->IsCancelled() || aborting()) cancelled_.store(true, std::memory_order_relaxed);
}

void CallControl::Watch() {
  std::unique_lock<std::mutex> lock(mu_);
  while (!done_) {
    Poll();
    cv_.wait_for(lock, std::chrono::milliseconds(10));
  }
}

}  // namespace disktune

#include "server/service/tune_driver.h"

#include <mutex>
#include <optional>
#include <shared_mutex>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace disktune {

absl::StatusOr<DrivenTune> DriveTune(SessionEntry& entry, TuneWork& work, int64_t revision,
                                     const CallControl& call, const grpc::ServerContext& context,
                                     absl::FunctionRef<bool(int64_t revision)> report) {
  const auto start = SteadyClock::now();
  bool done = false;
  bool client_gone = false;
  auto last_sent = SteadyClock::now() - kTuneProgressInterval;
  while (!done) {
    bool prepared = false;
    {
      // A tile group of a large session (up to about 0.5 s at 10^6 disks) only reads the packing
      // while its tiles are tuned: readers go on meanwhile, and the exclusive lock below only
      // writes the group back. This call alone writes the packing (the claim).
      const std::shared_lock<SessionMutex> lock(entry.mutex());
      prepared = work.Prepare(entry.packing(), call.control());
    }
    {
      // Each slice ends with a valid packing; readers in between see it whole.
      const std::unique_lock<SessionMutex> lock(entry.mutex());
      const int64_t applied_before = work.applied();
      // Sub-slices (TuneWork::Step) until the slice's time is up: the work is cut at the same
      // attempts whatever the timing (the density tuner re-reads N for its stall windows at each
      // Run call, so slices cut by the clock would change its phase switches). A tile group ends
      // the slice, so that the next one is prepared under the shared lock.
      const auto slice_end = SteadyClock::now() + kTuneSlice;
      absl::StatusOr<bool> stepped;
      do {
        stepped = work.Step(entry.mutable_packing(), call.control());
      } while (stepped.ok() && !*stepped && !prepared && SteadyClock::now() < slice_end &&
               !work.NextStepPrepares(entry.packing()));
      if (work.applied() != applied_before) entry.set_revision(++revision);
      if (!stepped.ok()) return stepped.status();
      done = *stepped;
    }
    if (done) break;
    const auto now = SteadyClock::now();
    if (now - last_sent >= kTuneProgressInterval) {
      last_sent = now;
      if (!report(revision)) {
        client_gone = true;
        break;
      }
    }
  }

  const auto stopped_at = [&] {
    return absl::StrFormat("the session was left valid at revision %d", revision);
  };
  const bool stopped = client_gone || work.Cancelled() || work.DeadlineExceeded();
  if (!stopped) return DrivenTune{revision};
  if (call.aborting()) {
    return absl::UnavailableError(
        absl::StrCat("the server is shutting down and stopped this Tune; ", stopped_at()));
  }
  // gRPC reports a passed deadline as a cancelled context too; tell the two apart by the clock.
  if (!client_gone &&
      (work.DeadlineExceeded() || context.deadline() <= std::chrono::system_clock::now())) {
    return absl::DeadlineExceededError(
        absl::StrCat("the deadline passed after ", absl::StrFormat("%.3f", SecondsSince(start)),
                     " s of tuning; ", stopped_at(),
                     "; give a longer deadline (disktune --timeout) or a max_seconds budget"));
  }
  return absl::CancelledError(absl::StrCat("the call was cancelled; ", stopped_at()));
}

}  // namespace disktune

#include "server/service/tune_driver.h"

#include <mutex>
#include <optional>
#include <shared_mutex>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace disktune {
namespace {

// Tracks the packing's changes (Packing::StartTrackingChanges) while a Tune runs, however it
// ends; nothing for a null entry (a store that keeps nothing). Started and stopped under the
// exclusive lock, as readers read the tracker's size.
class TrackedChanges {
 public:
  explicit TrackedChanges(SessionEntry* entry) : entry_(entry) {
    if (entry_ == nullptr) return;
    const std::unique_lock<SessionMutex> lock(entry_->mutex());
    entry_->mutable_packing().StartTrackingChanges();
  }
  TrackedChanges(const TrackedChanges&) = delete;
  TrackedChanges& operator=(const TrackedChanges&) = delete;
  ~TrackedChanges() {
    if (entry_ == nullptr) return;
    const std::unique_lock<SessionMutex> lock(entry_->mutex());
    entry_->mutable_packing().StopTrackingChanges();
  }

 private:
  SessionEntry* const entry_;
};

}  // namespace

absl::StatusOr<DrivenTune> DriveTune(
    SessionEntry& entry, absl::string_view id, DurableStore& durable, DensityTuner& tuner,
    int64_t revision, const CallControl& call, const grpc::ServerContext& context,
    absl::FunctionRef<bool(const TuningProgress& progress, int64_t revision)> report) {
  const auto start = SteadyClock::now();
  // The slices' changes, for the store's change logs (the claim: this call alone writes).
  const TrackedChanges tracked(durable.durable() ? &entry : nullptr);
  absl::Status store_error;
  std::optional<TuningResult> result;
  bool client_gone = false;
  auto last_sent = SteadyClock::now() - kTuneProgressInterval;
  while (!result.has_value()) {
    bool prepared = false;
    {
      // A tile group of a large session (up to about 0.5 s at 10^6 disks) only reads the packing
      // while its tiles are tuned: readers go on meanwhile, and the exclusive lock below only
      // writes the group back. This call alone writes the packing (the claim).
      const std::shared_lock<SessionMutex> lock(entry.mutex());
      prepared = tuner.PrepareTiledGroup(entry.packing(), call.control());
    }
    {
      // Each slice ends with a valid packing; readers in between see it whole.
      const std::unique_lock<SessionMutex> lock(entry.mutex());
      const int64_t applied_before = tuner.progress().applied;
      // Sub-slices that end at once return at the tuner's next check, a fixed number of attempts
      // in: the work is cut at the same attempts whatever the timing, which keeps it
      // deterministic (the tuner re-reads N for its stall windows at each Run call, so slices
      // cut by the clock would change its phase switches). A tile group ends the slice, so that
      // the next one is prepared under the shared lock.
      const auto slice_end = SteadyClock::now() + kTuneSlice;
      do {
        result = tuner.Run(entry.mutable_packing(), call.control(), SteadyClock::time_point::min());
      } while (!result.has_value() && !prepared && SteadyClock::now() < slice_end &&
               !tuner.NextStepIsTiledGroup(entry.packing()));
      // Stored before it is set, so no reader nor progress message sees a revision that is not.
      const absl::StatusOr<bool> committed =
          entry.journal().Commit(durable, id, entry.mutable_packing(), revision + 1,
                                 tuner.progress().applied != applied_before);
      if (!committed.ok()) {
        store_error = committed.status();
      } else if (*committed) {
        entry.set_revision(++revision);
      }
    }
    if (!store_error.ok()) return store_error;  // it names the revision the session stays at
    if (entry.journal().CheckpointDue(entry.packing())) {
      // Readers go on meanwhile; a checkpoint that fails loses nothing (the logs stay).
      const std::shared_lock<SessionMutex> lock(entry.mutex());
      (void)entry.journal().Checkpoint(durable, id, entry.packing(), revision);
    }
    if (result.has_value()) break;
    const auto now = SteadyClock::now();
    if (now - last_sent >= kTuneProgressInterval) {
      last_sent = now;
      if (!report(tuner.progress(), revision)) {
        client_gone = true;
        break;
      }
    }
  }

  const auto stopped_at = [&] {
    return absl::StrFormat("the session was left valid at revision %d", revision);
  };
  const bool stopped = client_gone || result->stop == TuningStop::kCancelled ||
                       result->stop == TuningStop::kDeadlineExceeded;
  if (!stopped) return DrivenTune{*std::move(result), revision};
  if (call.aborting()) {
    return absl::UnavailableError(
        absl::StrCat("the server is shutting down and stopped this Tune; ", stopped_at()));
  }
  // gRPC reports a passed deadline as a cancelled context too; tell the two apart by the clock.
  if (!client_gone && (result->stop == TuningStop::kDeadlineExceeded ||
                       context.deadline() <= std::chrono::system_clock::now())) {
    return absl::DeadlineExceededError(
        absl::StrCat("the deadline passed after ", absl::StrFormat("%.3f", SecondsSince(start)),
                     " s of tuning; ", stopped_at(),
                     "; give a longer deadline (disktune --timeout) or a max_seconds budget"));
  }
  return absl::CancelledError(absl::StrCat("the call was cancelled; ", stopped_at()));
}

}  // namespace disktune

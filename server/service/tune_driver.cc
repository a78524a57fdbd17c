#include "server/service/tune_driver.h"

#include <algorithm>
#include <chrono>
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

// Sends progress at most every kTuneProgressInterval (the first at once).
class ProgressPacer {
 public:
  explicit ProgressPacer(absl::FunctionRef<bool(int64_t revision)> report) : report_(report) {}
  // False once the client is gone.
  bool MaybeSend(int64_t revision) {
    const auto now = SteadyClock::now();
    if (now - last_sent_ < kTuneProgressInterval) return true;
    last_sent_ = now;
    return report_(revision);
  }

 private:
  absl::FunctionRef<bool(int64_t revision)> report_;
  SteadyClock::time_point last_sent_ = SteadyClock::now() - kTuneProgressInterval;
};

// How a Tune that ran its slices ends: its revision, or the error that says why it stopped early
// and at which revision the session was left.
absl::StatusOr<DrivenTune> EndOfTune(bool client_gone, bool cancelled, bool deadline_exceeded,
                                     int64_t revision, SteadyClock::time_point start,
                                     const CallControl& call, const grpc::ServerContext& context) {
  const auto stopped_at = [&] {
    return absl::StrFormat("the session was left valid at revision %d", revision);
  };
  const bool stopped = client_gone || cancelled || deadline_exceeded;
  if (!stopped) return DrivenTune{revision};
  if (call.aborting()) {
    return absl::UnavailableError(
        absl::StrCat("the server is shutting down and stopped this Tune; ", stopped_at()));
  }
  // gRPC reports a passed deadline as a cancelled context too; tell the two apart by the clock.
  if (!client_gone &&
      (deadline_exceeded || context.deadline() <= std::chrono::system_clock::now())) {
    return absl::DeadlineExceededError(
        absl::StrCat("the deadline passed after ", absl::StrFormat("%.3f", SecondsSince(start)),
                     " s of tuning; ", stopped_at(),
                     "; give a longer deadline (disktune --timeout) or a max_seconds budget"));
  }
  return absl::CancelledError(absl::StrCat("the call was cancelled; ", stopped_at()));
}

}  // namespace

absl::StatusOr<DrivenTune> DriveTune(SessionEntry& entry, absl::string_view id,
                                     DurableStore& durable, TuneWork& work, int64_t revision,
                                     const CallControl& call, const grpc::ServerContext& context,
                                     absl::FunctionRef<bool(int64_t revision)> report) {
  const auto start = SteadyClock::now();
  // The slices' changes, for the store's change logs (the claim: this call alone writes).
  const TrackedChanges tracked(durable.durable() ? &entry : nullptr);
  bool done = false;
  bool client_gone = false;
  ProgressPacer pacer(report);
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
      // Stored before it is set, so no reader nor progress message sees a revision that is not;
      // a work error keeps (and stores) what the slice did.
      const absl::StatusOr<bool> committed =
          entry.journal().Commit(durable, entry.tenant(), id, entry.mutable_packing(), revision + 1,
                                 work.applied() != applied_before);
      if (!committed.ok()) return committed.status();  // it names the revision the session stays at
      if (*committed) entry.set_revision(++revision);
      if (!stepped.ok()) return stepped.status();
      done = *stepped;
    }
    if (entry.journal().CheckpointDue(entry.packing())) {
      // Readers go on meanwhile; a checkpoint that fails loses nothing (the logs stay).
      const std::shared_lock<SessionMutex> lock(entry.mutex());
      (void)entry.journal().Checkpoint(durable, entry.tenant(), id, entry.packing(), revision);
    }
    if (done) break;
    if (!pacer.MaybeSend(revision)) {
      client_gone = true;
      break;
    }
  }

  return EndOfTune(client_gone, !client_gone && work.Cancelled(),
                   !client_gone && work.DeadlineExceeded(), revision, start, call, context);
}

absl::StatusOr<DrivenTune> DriveSurfaceTune(SessionEntry& entry, absl::string_view id,
                                            DurableStore& durable, SurfaceTuneWork& work,
                                            int64_t revision, const CallControl& call,
                                            const grpc::ServerContext& context,
                                            absl::FunctionRef<bool(int64_t revision)> report) {
  const auto start = SteadyClock::now();
  const SurfaceMesh mesh = entry.surface()->mesh;  // the claim: no other writer
  bool client_gone = false;
  bool done = false;
  ProgressPacer pacer(report);
  int64_t applied = work.applied();
  // At least kSurfaceTuneSlice, and four times the last verification: that keeps the verifying
  // under a fifth of the time.
  SteadyClock::duration slice = kSurfaceTuneSlice;
  while (!done) {
    absl::StatusOr<bool> ran = work.Run(call.control(), SteadyClock::now() + slice);
    if (!ran.ok()) {
      return absl::Status(ran.status().code(),
                          absl::StrFormat("%s; the session was left valid at revision %d",
                                          ran.status().message(), revision));
    }
    done = *ran;
    if (work.applied() != applied) {
      applied = work.applied();
      // Verified whatever the call's state: the slice is short and its packing must be served
      // whole or not at all.
      SurfacePacking packing = work.packing();
      const auto verify_start = SteadyClock::now();
      absl::StatusOr<SurfacePackingStats> stats = VerifySurfacePacking(mesh, packing);
      if (!stats.ok()) return stats.status();
      if (!stats->stats.conflict_free || !stats->stats.maximal) {
        return absl::InternalError(absl::StrFormat(
            "surface tuning made a packing that failed verification (conflict_free = %s, maximal "
            "= %s, min_distance_ratio = %.17g, max_gap_ratio = %.17g); it was not kept: the "
            "session was left at revision %d; please report this with the session's create "
            "request and this Tune request",
            stats->stats.conflict_free ? "true" : "false", stats->stats.maximal ? "true" : "false",
            stats->stats.min_distance_ratio, stats->stats.max_gap_ratio, revision));
      }
      const SteadyClock::duration verifying = SteadyClock::now() - verify_start;
      // Stored before it is set, so that no reader nor progress message sees a revision that is
      // not (the claim: this call alone writes the journal).
      if (absl::Status stored =
              entry.journal().CommitSurface(durable, entry.tenant(), id, packing, revision + 1);
          !stored.ok()) {
        return absl::Status(stored.code(), absl::StrFormat("%s; the session stays at revision %d",
                                                           stored.message(), revision));
      }
      slice = std::max<SteadyClock::duration>(kSurfaceTuneSlice, 4 * verifying);
      auto next = std::make_shared<const SurfaceSession>(
          SurfaceSession{mesh, std::move(packing), *std::move(stats),
                         std::chrono::duration<double>(verifying).count()});
      const std::unique_lock<SessionMutex> lock(entry.mutex());
      entry.ReplaceSurface(std::move(next), ++revision);
    }
    if (done) break;
    if (!pacer.MaybeSend(revision)) {
      client_gone = true;
      break;
    }
  }
  return EndOfTune(client_gone, !client_gone && work.Cancelled(),
                   !client_gone && work.DeadlineExceeded(), revision, start, call, context);
}

}  // namespace disktune

// The protocol of a Tune on a held session: the tuner runs in time slices under the session's
// exclusive lock, so readers in between see whole revisions; a tiled group is prepared under the
// shared lock; each slice that changed the packing is a new revision, stored in the durable store
// (its change log) before it is set, so that no reader nor progress message sees a revision that
// is not stored; progress goes out at most every kTuneProgressInterval. The handler validates,
// claims and converts around it. One driver serves every objective (density, non-obtuse) through
// TuneWork.
#ifndef DISKTUNE_SERVER_SERVICE_TUNE_DRIVER_H_
#define DISKTUNE_SERVER_SERVICE_TUNE_DRIVER_H_

#include <chrono>
#include <cstdint>
#include <optional>
#include <utility>

#include "absl/functional/function_ref.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "server/engine/nonobtuse/non_obtuse_tuner.h"
#include "server/engine/nonobtuse/surface_density_tuner.h"
#include "server/engine/nonobtuse/surface_non_obtuse_tuner.h"
#include "server/engine/tuning/density_tuner.h"
#include "server/service/call_control.h"
#include "server/service/durable_store.h"
#include "server/service/session_store.h"

namespace disktune {

// Exclusive-lock slices of a Tune: readers and writers interleave at this grain.
inline constexpr std::chrono::milliseconds kTuneSlice{50};
// Progress messages go out at most this often.
inline constexpr std::chrono::milliseconds kTuneProgressInterval{100};
// A surface session's shortest slice (DriveSurfaceTune): each revision is verified in full before
// it is set (about 0.15 s at 10^4 disks), so its slices are longer, at least four verifications.
inline constexpr std::chrono::milliseconds kSurfaceTuneSlice{250};

// What a Tune runs, one sub-slice at a time.
class TuneWork {
 public:
  virtual ~TuneWork() = default;
  // Under the shared lock before each slice: work that only reads the packing (a density tune's
  // tile group), for the next Step to write back; whether there was some.
  virtual bool Prepare(const Packing& /*packing*/, const RunControl& /*control*/) { return false; }
  virtual bool NextStepPrepares(const Packing& /*packing*/) const { return false; }
  // One sub-slice under the exclusive lock: true once the work stopped. A slice end at once
  // returns at the tuner's next check, a fixed number of attempts in: the work is cut at the same
  // attempts whatever the timing, which keeps it deterministic.
  virtual absl::StatusOr<bool> Step(Packing& packing, const RunControl& control) = 0;
  virtual int64_t applied() const = 0;
  // Once stopped: whether by a cancel or by the deadline.
  virtual bool Cancelled() const = 0;
  virtual bool DeadlineExceeded() const = 0;
};

class DensityTuneWork final : public TuneWork {
 public:
  explicit DensityTuneWork(DensityTuner tuner) : tuner_(std::move(tuner)) {}
  bool Prepare(const Packing& packing, const RunControl& control) override {
    return tuner_.PrepareTiledGroup(packing, control);
  }
  bool NextStepPrepares(const Packing& packing) const override {
    return tuner_.NextStepIsTiledGroup(packing);
  }
  absl::StatusOr<bool> Step(Packing& packing, const RunControl& control) override {
    result_ = tuner_.Run(packing, control, std::chrono::steady_clock::time_point::min());
    return result_.has_value();
  }
  int64_t applied() const override { return tuner_.progress().applied; }
  bool Cancelled() const override { return result_->stop == TuningStop::kCancelled; }
  bool DeadlineExceeded() const override { return result_->stop == TuningStop::kDeadlineExceeded; }
  const TuningProgress& progress() const { return tuner_.progress(); }
  const TuningResult& result() const { return *result_; }

 private:
  DensityTuner tuner_;
  std::optional<TuningResult> result_;
};

class NonObtuseTuneWork final : public TuneWork {
 public:
  explicit NonObtuseTuneWork(NonObtuseTuner tuner) : tuner_(std::move(tuner)) {}
  absl::StatusOr<bool> Step(Packing& packing, const RunControl& control) override {
    absl::StatusOr<std::optional<NonObtuseResult>> result =
        tuner_.Run(packing, control, std::chrono::steady_clock::time_point::min());
    if (!result.ok()) return result.status();
    if (result->has_value()) result_ = std::move(*result);
    return result_.has_value();
  }
  int64_t applied() const override { return tuner_.progress().applied; }
  bool Cancelled() const override { return result_->stop == NonObtuseStop::kCancelled; }
  bool DeadlineExceeded() const override {
    return result_->stop == NonObtuseStop::kDeadlineExceeded;
  }
  const NonObtuseProgress& progress() const { return tuner_.progress(); }
  const NonObtuseResult& result() const { return *result_; }

 private:
  NonObtuseTuner tuner_;
  std::optional<NonObtuseResult> result_;
};

struct DrivenTune {
  int64_t revision = 0;  // the session's revision at the end
};

// Runs `work` on `entry`'s packing (the tenant's session `id`, kept in `durable`; the tenant is
// entry.tenant()), which starts at `revision`, until it stops. The caller holds the session's
// tuning claim (no other writer) and no lock. `report` is called with the revision when progress
// is due and returns false when the client has gone. A stop by cancellation, deadline, the
// server's shutdown or a gone client is an error status (CANCELLED, DEADLINE_EXCEEDED,
// UNAVAILABLE) that says at which revision the session was left, valid; so is an error of the
// work itself (its revision is kept, stored), and a store that fails (RESOURCE_EXHAUSTED when
// full, UNAVAILABLE): the slice it could not store is undone, and the session stays at its last
// stored revision.
absl::StatusOr<DrivenTune> DriveTune(SessionEntry& entry, absl::string_view id,
                                     DurableStore& durable, TuneWork& work, int64_t revision,
                                     const CallControl& call, const grpc::ServerContext& context,
                                     absl::FunctionRef<bool(int64_t revision)> report);

// What a Tune on a surface session runs: a surface tuner, one slice at a time, on its own copy of
// the packing.
class SurfaceTuneWork {
 public:
  virtual ~SurfaceTuneWork() = default;
  // Until `slice_end` or a stop: true once the work stopped.
  virtual absl::StatusOr<bool> Run(const RunControl& control,
                                   RunControl::Clock::time_point slice_end) = 0;
  virtual SurfacePacking packing() const = 0;
  virtual int64_t applied() const = 0;
  virtual bool Cancelled() const = 0;
  virtual bool DeadlineExceeded() const = 0;
};

// A surface tuner as SurfaceTuneWork: SurfaceNonObtuseTuneWork and SurfaceDensityTuneWork.
template <class Tuner, class Result>
class SurfaceTunerWork final : public SurfaceTuneWork {
 public:
  explicit SurfaceTunerWork(Tuner tuner) : tuner_(std::move(tuner)) {}
  absl::StatusOr<bool> Run(const RunControl& control,
                           RunControl::Clock::time_point slice_end) override {
    absl::StatusOr<std::optional<Result>> result = tuner_.Run(control, slice_end);
    if (!result.ok()) return result.status();
    if (result->has_value()) result_ = std::move(*result);
    return result_.has_value();
  }
  SurfacePacking packing() const override { return tuner_.packing(); }
  int64_t applied() const override { return tuner_.progress().applied; }
  bool Cancelled() const override { return result_->stop == Stop::kCancelled; }
  bool DeadlineExceeded() const override { return result_->stop == Stop::kDeadlineExceeded; }
  const auto& progress() const { return tuner_.progress(); }
  const Result& result() const { return *result_; }

 private:
  using Stop = decltype(Result::stop);
  Tuner tuner_;
  std::optional<Result> result_;
};

using SurfaceNonObtuseTuneWork = SurfaceTunerWork<SurfaceNonObtuseTuner, SurfaceNonObtuseResult>;
using SurfaceDensityTuneWork = SurfaceTunerWork<SurfaceDensityTuner, TuningResult>;

// The same protocol for a surface session: `work` (made from the entry's surface session at
// `revision`) runs without the lock, a slice of at least kSurfaceTuneSlice (and four times the
// last verification) at a time; after each slice that changed the packing, the new packing is
// verified in full (outside the lock), stored whole in `durable` (SessionJournal::CommitSurface)
// and set as the next revision under the exclusive lock, so that readers, progress messages and
// a restart only ever see verified, stored revisions. A revision that fails verification is
// never set (INTERNAL), nor one the store refuses (its error); the session stays at the last.
// Stops as DriveTune.
absl::StatusOr<DrivenTune> DriveSurfaceTune(SessionEntry& entry, absl::string_view id,
                                            DurableStore& durable, SurfaceTuneWork& work,
                                            int64_t revision, const CallControl& call,
                                            const grpc::ServerContext& context,
                                            absl::FunctionRef<bool(int64_t revision)> report);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_TUNE_DRIVER_H_

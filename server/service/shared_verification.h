// One verification per revision, shared by every reader of a session (issue 9): readers that
// arrive while a verification runs wait for it instead of verifying the same packing again, and
// at most one verification of a session runs at a time, so readers never multiply the work a
// Tune competes with.
#ifndef DISKTUNE_SERVER_SERVICE_SHARED_VERIFICATION_H_
#define DISKTUNE_SERVER_SERVICE_SHARED_VERIFICATION_H_

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "server/engine/packing/packing_stats.h"

namespace disktune {

// Verified figures of one revision.
struct CachedStats {
  int64_t revision = 0;
  PackingStats stats;
  double verify_seconds = 0;
};

class SharedVerification {
 public:
  // Verifies the session's current state (a snapshot: the function takes its own lock) and
  // returns the figures of the revision it verified.
  using VerifyFn = std::function<absl::StatusOr<CachedStats>()>;
  // Non-OK when the waiting caller should give up (its call was cancelled or timed out).
  using StopFn = std::function<absl::Status()>;

  // Figures of revision `revision` or a later one: the cached ones when they are that recent,
  // else those of the verification in flight when it is (joined), else of a verification this
  // caller runs once the one in flight has ended. A verification that fails is not shared: each
  // waiter then tries again, one of them verifying. With `yield` (a Tune is running on the
  // session), a new verification starts no sooner than the last one took after it ended: readers
  // take at most half a core from the Tune, and wait longer instead.
  absl::StatusOr<CachedStats> AtLeast(int64_t revision, const VerifyFn& verify, const StopFn& stop,
                                      bool yield = false);

  // Figures known without verifying (the create's own verification); kept if newer.
  void Put(CachedStats stats);
  // The cached figures if they describe `revision` exactly.
  std::optional<CachedStats> Cached(int64_t revision) const;
  // Verifications run so far (for tests).
  int64_t runs() const;

 private:
  void PutLocked(CachedStats stats);

  mutable std::mutex mu_;
  std::condition_variable done_;
  std::optional<CachedStats> cached_;                    // guarded by mu_
  bool running_ = false;                                 // guarded by mu_
  std::chrono::steady_clock::time_point last_end_;       // guarded by mu_
  std::chrono::steady_clock::duration last_duration_{};  // guarded by mu_
  int64_t runs_ = 0;                                     // guarded by mu_
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_SHARED_VERIFICATION_H_

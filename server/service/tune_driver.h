// The protocol of a Tune on a held session: the tuner runs in time slices under the session's
// exclusive lock, so readers in between see whole revisions; a tiled group is prepared under the
// shared lock; each slice that changed the packing is a new revision, stored in the durable store
// (its change log) before it is set, so that no reader nor progress message sees a revision that
// is not stored; progress goes out at most every kTuneProgressInterval. The handler validates,
// claims and converts around it.
#ifndef DISKTUNE_SERVER_SERVICE_TUNE_DRIVER_H_
#define DISKTUNE_SERVER_SERVICE_TUNE_DRIVER_H_

#include <chrono>
#include <cstdint>

#include "absl/functional/function_ref.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "server/engine/tuning/density_tuner.h"
#include "server/service/call_control.h"
#include "server/service/durable_store.h"
#include "server/service/session_store.h"

namespace disktune {

// Exclusive-lock slices of a Tune: readers and writers interleave at this grain.
inline constexpr std::chrono::milliseconds kTuneSlice{50};
// Progress messages go out at most this often.
inline constexpr std::chrono::milliseconds kTuneProgressInterval{100};

struct DrivenTune {
  TuningResult result;
  int64_t revision = 0;  // the session's revision at the end
};

// Runs `tuner` on `entry`'s packing (session `id`, kept in `durable`), which starts at
// `revision`, until it stops. The caller holds the session's tuning claim (no other writer) and
// no lock. `report` gets the progress at a revision and returns false when the client has gone. A
// stop by cancellation, deadline, the server's shutdown or a gone client is an error status
// (CANCELLED, DEADLINE_EXCEEDED, UNAVAILABLE) that says at which revision the session was left,
// valid; so is a store that fails (RESOURCE_EXHAUSTED when full, UNAVAILABLE): the slice it could
// not store is undone, and the session stays at its last stored revision.
absl::StatusOr<DrivenTune> DriveTune(
    SessionEntry& entry, absl::string_view id, DurableStore& durable, DensityTuner& tuner,
    int64_t revision, const CallControl& call, const grpc::ServerContext& context,
    absl::FunctionRef<bool(const TuningProgress& progress, int64_t revision)> report);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_TUNE_DRIVER_H_

// How a session's packing reaches the durable store: its request and initial points when it is
// created, then each revision as the change log of the slice that made it (a Tune), and a whole
// packing (a checkpoint) whenever the logs since the last one outweigh it, so that a restart
// replays at most about one packing's worth of logs. A revision is stored before any reader can
// see it: the Tune commits it under the session's exclusive lock, before it sets the revision.
#ifndef DISKTUNE_SERVER_SERVICE_SESSION_JOURNAL_H_
#define DISKTUNE_SERVER_SERVICE_SESSION_JOURNAL_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "server/engine/packing/packing.h"
#include "server/engine/packing/surface_packing.h"
#include "server/service/durable_store.h"

namespace disktune {

class SessionJournal {
 public:
  SessionJournal() = default;
  // A journal that goes on from a restored session: `digest` of its packing, `log_bytes` of
  // change logs stored since its last checkpoint (or its initial points).
  SessionJournal(uint64_t digest, int64_t log_bytes) : digest_(digest), log_bytes_(log_bytes) {}

  // The lease epoch (DurableStore::AcquireLease) this copy of the session was created or loaded
  // under: its writes are fenced on it, so that a copy another replica has written past since can
  // write nothing. Set before the entry is shared, then immutable.
  int64_t lease_epoch() const { return lease_epoch_; }
  void set_lease_epoch(int64_t epoch) { lease_epoch_ = epoch; }

  // Stores the tenant's new session `id` at revision 1 (all or nothing), under this process's
  // lease on a shared store.
  absl::Status Create(DurableStore& store, absl::string_view tenant, absl::string_view id,
                      std::string spec, const Packing& packing);
  // The same for a surface session (issue 13): its packing stored whole (EncodeSurfacePacking)
  // as revision 1.
  absl::Status CreateSurface(DurableStore& store, absl::string_view tenant, absl::string_view id,
                             std::string spec, const SurfacePacking& packing);
  // A surface session's packing at `revision` (the one after the last stored), stored whole as
  // that revision's record: a restart serves the last one stored (RecoverSession). Nothing is
  // stored when the store keeps nothing. Under the session's lease on a shared store.
  absl::Status CommitSurface(DurableStore& store, absl::string_view tenant, absl::string_view id,
                             const SurfacePacking& packing, int64_t revision);
  // Stores the changes `packing` tracked since the last commit as revision `revision`, if there
  // are any or `changed` says the slice changed the packing (true then: a revision was made).
  // When the store fails, the changes are undone (the packing is back at the last stored
  // revision) and the store's error is returned, naming that revision. By the session's one
  // writer, under its exclusive lock. A packing not tracked (the store keeps nothing) makes a
  // revision exactly when `changed`. A slice that stores nothing still renews the lease of a
  // shared store (ABORTED when it was lost, so that the Tune stops).
  absl::StatusOr<bool> Commit(DurableStore& store, absl::string_view tenant, absl::string_view id,
                              Packing& packing, int64_t revision, bool changed);
  // Whether the logs since the last checkpoint outweigh a whole packing of `packing`'s size.
  bool CheckpointDue(const Packing& packing) const;
  // Stores `packing` (at `revision`, already committed) as the session's checkpoint. A failure
  // loses nothing (the logs stay); the caller may go on and try again later.
  absl::Status Checkpoint(DurableStore& store, absl::string_view tenant, absl::string_view id,
                          const Packing& packing, int64_t revision);

  uint64_t digest() const { return digest_; }

 private:
  // What Create and CreateSurface share: the session stored with its first revision, `encoded`
  // with `digest`, and its lease taken.
  absl::Status CreateEncoded(DurableStore& store, absl::string_view tenant, absl::string_view id,
                             std::string spec, std::string encoded, uint64_t digest);

  uint64_t digest_ = 0;    // of the packing at the last stored revision
  int64_t log_bytes_ = 0;  // change logs stored since the last checkpoint
  int64_t lease_epoch_ = 0;
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_SESSION_JOURNAL_H_

#include "server/service/session_journal.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "server/engine/base/status_macros.h"
#include "server/service/stored_records.h"

namespace disktune {
namespace {

// A whole packing's record: what a checkpoint costs.
int64_t PackingRecordBytes(const Packing& packing) { return 44 + 20 * packing.size(); }

}  // namespace

absl::Status SessionJournal::CreateEncoded(DurableStore& store, absl::string_view tenant,
                                           absl::string_view id, std::string spec,
                                           std::string encoded, uint64_t digest) {
  digest_ = digest;
  log_bytes_ = 0;
  if (!store.durable()) return absl::OkStatus();
  StoredSession session;
  session.tenant = std::string(tenant);
  session.id = std::string(id);
  session.spec = std::move(spec);
  session.initial = {1, std::move(encoded), digest_};
  RETURN_IF_ERROR(store.CreateSession(session));
  ASSIGN_OR_RETURN(lease_epoch_, store.AcquireLease(tenant, id));
  return absl::OkStatus();
}

absl::Status SessionJournal::Create(DurableStore& store, absl::string_view tenant,
                                    absl::string_view id, std::string spec,
                                    const Packing& packing) {
  // Encoded only for a durable store: the in-memory one keeps nothing.
  return CreateEncoded(store, tenant, id, std::move(spec),
                       store.durable() ? EncodePacking(packing) : std::string(),
                       PackingDigest(packing));
}

absl::Status SessionJournal::CreateSurface(DurableStore& store, absl::string_view tenant,
                                           absl::string_view id, std::string spec,
                                           const SurfacePacking& packing) {
  return CreateEncoded(store, tenant, id, std::move(spec),
                       store.durable() ? EncodeSurfacePacking(packing) : std::string(),
                       SurfacePackingDigest(packing));
}

absl::Status SessionJournal::CommitSurface(DurableStore& store, absl::string_view tenant,
                                           absl::string_view id, const SurfacePacking& packing,
                                           int64_t revision) {
  const uint64_t digest = SurfacePackingDigest(packing);
  if (store.durable()) {
    RETURN_IF_ERROR(store.AppendRevision(
        tenant, id, {revision, EncodeSurfacePacking(packing), digest, lease_epoch_}));
  }
  digest_ = digest;
  return absl::OkStatus();
}

absl::StatusOr<bool> SessionJournal::Commit(DurableStore& store, absl::string_view tenant,
                                            absl::string_view id, Packing& packing,
                                            int64_t revision, bool changed) {
  if (!packing.tracking_changes()) return changed;
  PackingChanges changes = packing.TakeChanges();
  // A failed attempt may leave disks in other slots (an ejection undone appends the disk again):
  // a change to what readers see, hence a revision.
  if (changes.empty() && !changed) {
    if (store.shared()) {
      ASSIGN_OR_RETURN(const int64_t epoch, store.AcquireLease(tenant, id));
      if (epoch != lease_epoch_) {
        return absl::AbortedError(absl::StrCat(
            "session \"sessions/", id,
            "\" was taken over by another replica while this one tuned it; it stays at revision ",
            revision - 1, " here; call again"));
      }
    }
    return false;
  }
  const uint64_t digest = AdvanceDigest(digest_, changes);
  StoredRecord record{revision, EncodePackingChanges(changes), digest, lease_epoch_};
  if (absl::Status stored = store.AppendRevision(tenant, id, record); !stored.ok()) {
    // Nobody has seen these changes: undo them, so that what readers see stays what is stored.
    const absl::Status undone = packing.ApplyChanges(Inverse(changes));
    return absl::Status(stored.code(),
                        absl::StrCat(stored.message(), "; the session stays at revision ",
                                     revision - 1, undone.ok() ? "" : " (undo failed)"));
  }
  digest_ = digest;
  log_bytes_ += static_cast<int64_t>(record.bytes.size());
  return true;
}

bool SessionJournal::CheckpointDue(const Packing& packing) const {
  return log_bytes_ > PackingRecordBytes(packing);
}

absl::Status SessionJournal::Checkpoint(DurableStore& store, absl::string_view tenant,
                                        absl::string_view id, const Packing& packing,
                                        int64_t revision) {
  if (!store.durable()) return absl::OkStatus();
  RETURN_IF_ERROR(
      store.WriteCheckpoint(tenant, id, {revision, EncodePacking(packing), digest_, lease_epoch_}));
  log_bytes_ = 0;
  return absl::OkStatus();
}

}  // namespace disktune

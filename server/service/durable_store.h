// Where sessions outlive the process: a small interface over a database, the embedded SQLite
// store (sqlite_store.h) or a PostgreSQL one that replicas share (pg_store.h). It keeps bytes; what
// the bytes mean (stored_records.h) and whether they verify is the service's. Every write is
// durable when it returns OK (against a crash of the process; against power loss as the store's
// fsync setting says) and all or nothing; its errors say what to fix (RESOURCE_EXHAUSTED when the
// disk is full, UNAVAILABLE when the store cannot be written), and leave the stored state as it
// was.
#ifndef DISKTUNE_SERVER_SERVICE_DURABLE_STORE_H_
#define DISKTUNE_SERVER_SERVICE_DURABLE_STORE_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"

namespace disktune {

// One stored packing state: a record (stored_records.h) at a revision, with the digest of the
// packing it makes.
struct StoredRecord {
  int64_t revision = 0;
  std::string bytes;
  uint64_t digest = 0;
  // The lease epoch (AcquireLease) its writer holds the session under: a shared store refuses the
  // write (ABORTED) unless that lease is still this process's, in the write's own transaction
  // (fencing). Ignored by stores that are not shared.
  int64_t lease_epoch = 0;
};

// A session as stored, keyed by (tenant, id): each tenant has its own namespace of ids.
struct StoredSession {
  std::string tenant;  // the owner's name (Tenant::name; empty for an open server's sessions)
  std::string id;
  std::string spec;  // the resource's create-time fields (request: domain, sizing, seed, flags)
  int64_t tunes_started = 0;
  StoredRecord initial;                    // revision 1: the sampled packing
  std::optional<StoredRecord> checkpoint;  // a whole packing at a later revision
  std::vector<StoredRecord> revisions;     // change logs after the checkpoint (or revision 1)
};

class DurableStore {
 public:
  virtual ~DurableStore() = default;

  // Whether sessions outlive the process (false: VolatileStore).
  virtual bool durable() const = 0;
  // Where, for logs: "SQLite /var/lib/disktune/sessions.db (WAL, fsync normal)".
  virtual std::string Describe() const = 0;
  // Whether other processes (replicas) use the same store: sessions are then loaded on demand
  // and served under a lease (AcquireLease), never all restored at start.
  virtual bool shared() const { return false; }

  // Takes, or renews, this process's lease on the tenant's session `id`: while it lasts no other
  // process may write the session. Returns its epoch, which stays the same as long as no other
  // process held the session in between (a changed epoch: what this process holds in memory may
  // be stale, load it again). UNAVAILABLE while another process holds it (retry once its lease
  // expires), NOT_FOUND when not stored. Stores that are not shared always grant epoch 0.
  virtual absl::StatusOr<int64_t> AcquireLease(absl::string_view /*tenant*/,
                                               absl::string_view /*id*/) {
    return 0;
  }

  // A new session with its initial record (revisions and checkpoint empty). ALREADY_EXISTS when
  // the tenant's id is stored.
  virtual absl::Status CreateSession(const StoredSession& session) = 0;
  // The change log of `record.revision` of the tenant's session `id`, which must follow the last
  // one stored (CheckRevisionFollows: FAILED_PRECONDITION otherwise, nothing written); NOT_FOUND
  // when the session is not stored.
  virtual absl::Status AppendRevision(absl::string_view tenant, absl::string_view id,
                                      const StoredRecord& record) = 0;
  // A whole packing at `record.revision` (a revision already appended); the change logs up to it
  // and any older checkpoint are dropped.
  virtual absl::Status WriteCheckpoint(absl::string_view tenant, absl::string_view id,
                                       const StoredRecord& record) = 0;
  virtual absl::Status SetTunesStarted(absl::string_view tenant, absl::string_view id,
                                       int64_t tunes_started) = 0;
  // NOT_FOUND when the tenant has no such session stored.
  virtual absl::Status DeleteSession(absl::string_view tenant, absl::string_view id) = 0;
  // Calls `visit` for every stored session, every tenant's, in (tenant, id) order, one at a time
  // (only one session's records are held at once). A damaged session is still visited, with what
  // could be read; a visit's non-OK status stops the walk and is returned.
  virtual absl::Status ForEachSession(const std::function<absl::Status(StoredSession)>& visit) = 0;
  // Lets go of every lease this process holds, at its end (every call finished), so that other
  // replicas take its sessions at once rather than after the expiry. Nothing for stores that are
  // not shared.
  virtual absl::Status ReleaseLeases() { return absl::OkStatus(); }
  // The tenant's session `id` as stored (one consistent read); NOT_FOUND when it is not.
  virtual absl::StatusOr<StoredSession> LoadSession(absl::string_view tenant,
                                                    absl::string_view id) = 0;
};

// Keeps nothing: sessions live in memory only and are gone when the process ends.
class VolatileStore final : public DurableStore {
 public:
  bool durable() const override { return false; }
  std::string Describe() const override { return "memory only (sessions end with the process)"; }
  absl::Status CreateSession(const StoredSession&) override { return absl::OkStatus(); }
  absl::Status AppendRevision(absl::string_view, absl::string_view, const StoredRecord&) override {
    return absl::OkStatus();
  }
  absl::Status WriteCheckpoint(absl::string_view, absl::string_view, const StoredRecord&) override {
    return absl::OkStatus();
  }
  absl::Status SetTunesStarted(absl::string_view, absl::string_view, int64_t) override {
    return absl::OkStatus();
  }
  absl::Status DeleteSession(absl::string_view, absl::string_view) override {
    return absl::OkStatus();
  }
  absl::Status ForEachSession(const std::function<absl::Status(StoredSession)>&) override {
    return absl::OkStatus();
  }
  absl::StatusOr<StoredSession> LoadSession(absl::string_view, absl::string_view id) override {
    return absl::NotFoundError(absl::StrCat("session \"sessions/", id, "\" is not stored"));
  }
};

// The rule of AppendRevision for every store: `revision` must be `last` + 1, the newest revision
// stored for session `id`; FAILED_PRECONDITION otherwise (a gap or a repeat would make the
// restore see damage or lose a change).
absl::Status CheckRevisionFollows(absl::string_view id, int64_t last, int64_t revision);

struct ServerOptions;
// The store `options` ask for: the PostgreSQL store at `store` (a postgresql:// URL) when given,
// else VolatileStore for an empty data_dir, else the SQLite store there (the stores' Open errors).
absl::StatusOr<std::unique_ptr<DurableStore>> OpenDurableStore(const ServerOptions& options);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_DURABLE_STORE_H_

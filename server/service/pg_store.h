// The shared durable store: a PostgreSQL database (Debian's libpqxx 6.4 over libpq) that several
// disktuned replicas use at once. Every write is one transaction, durable when it commits (the
// server's own fsync and synchronous_commit settings say against what).
//
// Leases. A session is written by one replica at a time: a row of disktune_leases (owner,
// epoch, expires_at) per session. AcquireLease takes it when it is this replica's, free or
// expired, in one UPDATE (row-locked, so two replicas never both win); each write of the session
// checks, in its own transaction, that the row still names this replica and the epoch the writer
// was granted, and renews its expiry (fencing: a replica whose lease was taken over writes
// nothing, ABORTED). The epoch changes exactly when the session changes hands, so a replica that
// finds a new epoch knows its copy in memory may be stale and loads the session again.
// A lease row rather than advisory locks: an advisory lock belongs to one database connection,
// so it is lost silently with the connection (a reconnect, a pooler in transaction mode) while
// the replica still believes it holds it, and it gives no token to check a write against; the
// row survives reconnects, expires by itself when its replica dies, and its epoch fences writes.
#ifndef DISKTUNE_SERVER_SERVICE_PG_STORE_H_
#define DISKTUNE_SERVER_SERVICE_PG_STORE_H_

#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include "absl/status/statusor.h"
#include "server/service/durable_store.h"

namespace disktune {

class PgStore final : public DurableStore {
 public:
  struct Options {
    // postgresql://USER[:PASSWORD]@HOST:PORT/DATABASE[?PARAMS] (libpq's URL syntax).
    std::string url;
    // How long a lease lasts unrenewed.
    double lease_seconds = 10.0;
    // This replica's name in the lease rows; empty: HOSTNAME-PID-RANDOM, new at each start (a
    // restarted replica does not inherit the leases of the process it replaces).
    std::string owner;
  };

  // Connects, and creates (or migrates) the schema. UNAVAILABLE when the database cannot be
  // reached or written, FAILED_PRECONDITION for a schema a newer disktuned wrote.
  static absl::StatusOr<std::unique_ptr<PgStore>> Open(const Options& options);
  ~PgStore() override;
  PgStore(const PgStore&) = delete;
  PgStore& operator=(const PgStore&) = delete;

  bool durable() const override { return true; }
  bool shared() const override { return true; }
  std::string Describe() const override;
  absl::StatusOr<int64_t> AcquireLease(absl::string_view tenant, absl::string_view id) override;
  // Creates the session with this replica's lease on it.
  absl::Status CreateSession(const StoredSession& session) override;
  // Fenced on record.lease_epoch.
  absl::Status AppendRevision(absl::string_view tenant, absl::string_view id,
                              const StoredRecord& record) override;
  absl::Status WriteCheckpoint(absl::string_view tenant, absl::string_view id,
                               const StoredRecord& record) override;
  // Fenced on the epoch of this replica's last AcquireLease of the session.
  absl::Status SetTunesStarted(absl::string_view tenant, absl::string_view id,
                               int64_t tunes_started) override;
  absl::Status DeleteSession(absl::string_view tenant, absl::string_view id) override;
  absl::Status ForEachSession(const std::function<absl::Status(StoredSession)>& visit) override;
  absl::StatusOr<StoredSession> LoadSession(absl::string_view tenant,
                                            absl::string_view id) override;
  // Expires this replica's leases now; they keep its name, so the next holder gets a new epoch.
  absl::Status ReleaseLeases() override;

  const std::string& owner() const { return owner_; }

 private:
  struct Connection;
  class Transaction;
  using Key = std::pair<std::string, std::string>;
  struct Held {
    int64_t epoch = 0;
    // Conservative: counted from before the statement that renewed it was sent.
    std::chrono::steady_clock::time_point until;
  };

  PgStore(const Options& options, std::string owner);
  // Runs `body` in one transaction on the (re)connected connection, under mu_; any failure rolls
  // it back and is mapped to a status saying what to fix.
  absl::Status InTransaction(absl::string_view what,
                             const std::function<absl::Status(Transaction&)>& body);
  // In a write's transaction: the lease is still (owner_, epoch); renews it. ABORTED otherwise.
  absl::Status Fence(Transaction& txn, absl::string_view tenant, absl::string_view id,
                     int64_t epoch, absl::string_view what);
  int64_t HeldEpochLocked(absl::string_view tenant, absl::string_view id) const;
  // The rows of session.(tenant, id) into `session`, in one snapshot; NOT_FOUND when none.
  absl::Status ReadSession(Transaction& txn, StoredSession& session);

  const std::string url_;
  const std::string described_url_;  // without the password
  const double lease_seconds_;
  const std::string owner_;
  std::mutex mu_;                           // one transaction at a time on the connection
  std::unique_ptr<Connection> connection_;  // guarded by mu_; null until (re)connected
  std::map<Key, Held> held_;                // guarded by mu_: leases this replica was granted
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_PG_STORE_H_

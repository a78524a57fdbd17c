#include "server/service/pg_store.h"

#include <unistd.h>

#include <pqxx/pqxx>
#include <random>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "server/engine/base/status_macros.h"

namespace disktune {
namespace {

// 1: the first. A later version migrates from the ones before it in Open's transaction.
constexpr int kSchemaVersion = 1;
constexpr int kKindInitial = 0;
constexpr int kKindCheckpoint = 1;
// Replicas starting together serialise their schema work on this advisory lock ("DTUN").
constexpr int64_t kSchemaLockKey = 0x4454554e;

constexpr const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS disktune_schema(version INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS disktune_sessions(
  tenant TEXT NOT NULL,
  id TEXT NOT NULL,
  spec BYTEA NOT NULL,
  tunes_started BIGINT NOT NULL DEFAULT 0,
  PRIMARY KEY(tenant, id));
CREATE TABLE IF NOT EXISTS disktune_states(
  tenant TEXT NOT NULL,
  session_id TEXT NOT NULL,
  kind INTEGER NOT NULL,
  revision BIGINT NOT NULL,
  digest BIGINT NOT NULL,
  data BYTEA NOT NULL,
  PRIMARY KEY(tenant, session_id, kind),
  FOREIGN KEY(tenant, session_id) REFERENCES disktune_sessions(tenant, id) ON DELETE CASCADE);
CREATE TABLE IF NOT EXISTS disktune_revisions(
  tenant TEXT NOT NULL,
  session_id TEXT NOT NULL,
  revision BIGINT NOT NULL,
  digest BIGINT NOT NULL,
  data BYTEA NOT NULL,
  PRIMARY KEY(tenant, session_id, revision),
  FOREIGN KEY(tenant, session_id) REFERENCES disktune_sessions(tenant, id) ON DELETE CASCADE);
CREATE TABLE IF NOT EXISTS disktune_leases(
  tenant TEXT NOT NULL,
  session_id TEXT NOT NULL,
  owner TEXT NOT NULL,
  epoch BIGINT NOT NULL,
  expires_at TIMESTAMPTZ NOT NULL,
  PRIMARY KEY(tenant, session_id),
  FOREIGN KEY(tenant, session_id) REFERENCES disktune_sessions(tenant, id) ON DELETE CASCADE);
CREATE SEQUENCE IF NOT EXISTS disktune_lease_epochs;
)sql";

// The URL without its password, for logs and messages.
std::string WithoutPassword(const std::string& url) {
  const size_t scheme = url.find("://");
  const size_t at = url.find('@');
  if (scheme == std::string::npos || at == std::string::npos || at < scheme) return url;
  const size_t colon = url.find(':', scheme + 3);
  if (colon == std::string::npos || colon > at) return url;
  return absl::StrCat(url.substr(0, colon), ":***", url.substr(at));
}

// libpq waits for a connection as long as TCP does unless told: a store that cannot be reached
// is an error within seconds.
std::string WithConnectTimeout(const std::string& url) {
  if (absl::StrContains(url, "connect_timeout=")) return url;
  return absl::StrCat(url, absl::StrContains(url, "?") ? "&" : "?", "connect_timeout=5");
}

std::string DefaultOwner() {
  char host[256] = {};
  if (::gethostname(host, sizeof(host) - 1) != 0) host[0] = '\0';
  return absl::StrFormat("%s-%d-%08x", host, static_cast<int>(::getpid()),
                         static_cast<uint32_t>(std::random_device{}()));
}

pqxx::binarystring Blob(absl::string_view bytes) {
  return pqxx::binarystring(bytes.data(), bytes.size());
}

std::string BytesOf(const pqxx::field& field) {
  const pqxx::binarystring blob(field);
  return std::string(blob.get(), blob.size());
}

}  // namespace

struct PgStore::Connection {
  explicit Connection(const std::string& url) : connection(url) {}
  pqxx::connection connection;
};

class PgStore::Transaction {
 public:
  explicit Transaction(pqxx::connection& connection) : work(connection) {}
  pqxx::work work;
};

PgStore::PgStore(const Options& options, std::string owner)
    : url_(WithConnectTimeout(options.url)),
      described_url_(WithoutPassword(options.url)),
      lease_seconds_(options.lease_seconds),
      owner_(std::move(owner)) {}

PgStore::~PgStore() = default;

absl::StatusOr<std::unique_ptr<PgStore>> PgStore::Open(const Options& options) {
  std::unique_ptr<PgStore> store(
      new PgStore(options, options.owner.empty() ? DefaultOwner() : options.owner));
  // Every start writes (the schema, under its lock), so that a database this replica cannot write
  // is an error now rather than at the first create.
  int stored_version = 0;
  RETURN_IF_ERROR(store->InTransaction("create the session tables", [&](Transaction& txn) {
    txn.work.exec_params("SELECT pg_advisory_xact_lock($1)", kSchemaLockKey);
    txn.work.exec(kSchema);
    const pqxx::result version = txn.work.exec("SELECT max(version) FROM disktune_schema");
    if (!version.empty() && !version[0][0].is_null()) stored_version = version[0][0].as<int>();
    if (stored_version > kSchemaVersion) return absl::OkStatus();
    txn.work.exec("DELETE FROM disktune_schema");
    txn.work.exec_params("INSERT INTO disktune_schema(version) VALUES($1)", kSchemaVersion);
    return absl::OkStatus();
  }));
  if (stored_version > kSchemaVersion) {
    return absl::FailedPreconditionError(absl::StrCat(
        "the session tables in ", store->described_url_, " were written by a newer disktuned ",
        "(schema ", stored_version, ", this one reads ", kSchemaVersion,
        "); run that version, or give --store another database"));
  }
  return store;
}

std::string PgStore::Describe() const {
  return absl::StrFormat("PostgreSQL %s (shared; leases of %.3g s, this replica %s)",
                         described_url_, lease_seconds_, owner_);
}

absl::Status PgStore::InTransaction(absl::string_view what,
                                    const std::function<absl::Status(Transaction&)>& body) {
  const std::lock_guard<std::mutex> lock(mu_);
  const auto failed = [&](absl::StatusCode code, absl::string_view why) {
    return absl::Status(code, absl::StrCat("could not ", what, ": ", why));
  };
  try {
    if (connection_ == nullptr || !connection_->connection.is_open()) {
      connection_.reset();
      connection_ = std::make_unique<Connection>(url_);
      // A write stuck behind a lock or a full disk ends, as an error, within seconds.
      pqxx::nontransaction setup(connection_->connection);
      setup.exec("SET statement_timeout = '15s'");
    }
    Transaction txn(connection_->connection);
    absl::Status status = body(txn);
    if (status.ok()) txn.work.commit();  // else rolled back when txn goes
    return status;
  } catch (const pqxx::broken_connection& e) {
    connection_.reset();  // reconnect at the next call
    return failed(absl::StatusCode::kUnavailable,
                  absl::StrCat("the PostgreSQL store ", described_url_, " cannot be reached (",
                               e.what(), "); nothing was changed"));
  } catch (const pqxx::in_doubt_error& e) {
    connection_.reset();
    return failed(
        absl::StatusCode::kUnavailable,
        absl::StrCat("the connection to ", described_url_,
                     " broke during the commit: it may or may not be stored (", e.what(), ")"));
  } catch (const pqxx::sql_error& e) {
    const std::string state = e.sqlstate();
    const std::string detail = absl::StrCat(described_url_, ": ", e.what(), " (SQLSTATE ", state,
                                            "); nothing was changed");
    if (absl::StartsWith(state, "53")) {  // insufficient resources: disk full, out of memory
      return failed(absl::StatusCode::kResourceExhausted,
                    absl::StrCat("the database is out of space or memory (", detail, ")"));
    }
    if (state == "25006" || state == "42501" || absl::StartsWith(state, "08") ||
        absl::StartsWith(state, "57") || absl::StartsWith(state, "40") || state == "55P03" ||
        state == "55006") {
      // Read-only, no permission, connection, shutdown, timeout, conflicts: try again later.
      if (absl::StartsWith(state, "08") || absl::StartsWith(state, "57")) connection_.reset();
      return failed(absl::StatusCode::kUnavailable,
                    absl::StrCat("the database cannot be written now (", detail, ")"));
    }
    return failed(absl::StatusCode::kInternal, detail);
  } catch (const std::exception& e) {
    connection_.reset();
    return failed(absl::StatusCode::kInternal, absl::StrCat(described_url_, ": ", e.what()));
  }
}

int64_t PgStore::HeldEpochLocked(absl::string_view tenant, absl::string_view id) const {
  const auto it = held_.find(Key(tenant, id));
  return it == held_.end() ? 0 : it->second.epoch;
}

absl::Status PgStore::Fence(Transaction& txn, absl::string_view tenant, absl::string_view id,
                            int64_t epoch, absl::string_view what) {
  const auto sent = std::chrono::steady_clock::now();
  const pqxx::result renewed = txn.work.exec_params(
      "UPDATE disktune_leases SET expires_at = clock_timestamp() + make_interval(secs => $5) "
      "WHERE tenant = $1 AND session_id = $2 AND owner = $3 AND epoch = $4",
      std::string(tenant), std::string(id), owner_, epoch, lease_seconds_);
  const Key key(tenant, id);
  if (renewed.affected_rows() == 0) {
    held_.erase(key);
    return absl::AbortedError(absl::StrCat(
        "could not ", what, ": this replica no longer holds the lease of session \"sessions/", id,
        "\" (another replica took it over, or it was deleted); nothing was written; call again "
        "(the replica that holds it answers)"));
  }
  held_[key] = {epoch, sent + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                  std::chrono::duration<double>(lease_seconds_))};
  return absl::OkStatus();
}

absl::StatusOr<int64_t> PgStore::AcquireLease(absl::string_view tenant, absl::string_view id) {
  const auto lease = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(lease_seconds_));
  {
    // Held with more than half its time left: no other replica can have taken it meanwhile.
    const std::lock_guard<std::mutex> lock(mu_);
    const auto it = held_.find(Key(tenant, id));
    if (it != held_.end() && std::chrono::steady_clock::now() < it->second.until - lease / 2) {
      return it->second.epoch;
    }
  }
  int64_t epoch = 0;
  absl::Status held_elsewhere;
  RETURN_IF_ERROR(InTransaction("take the session's lease", [&](Transaction& txn) {
    const auto sent = std::chrono::steady_clock::now();
    // The epoch stays while the owner does: nobody else can have written in between.
    const pqxx::result taken = txn.work.exec_params(
        "UPDATE disktune_leases SET "
        "epoch = CASE WHEN owner = $3 THEN epoch ELSE nextval('disktune_lease_epochs') END, "
        "owner = $3, expires_at = clock_timestamp() + make_interval(secs => $4) "
        "WHERE tenant = $1 AND session_id = $2 AND (owner = $3 OR expires_at <= clock_timestamp()) "
        "RETURNING epoch",
        std::string(tenant), std::string(id), owner_, lease_seconds_);
    const Key key(tenant, id);
    if (!taken.empty()) {
      epoch = taken[0][0].as<int64_t>();
      held_[key] = {epoch, sent + lease};
      return absl::OkStatus();
    }
    held_.erase(key);
    const pqxx::result holder = txn.work.exec_params(
        "SELECT owner, EXTRACT(EPOCH FROM expires_at - clock_timestamp())::float8 "
        "FROM disktune_leases WHERE tenant = $1 AND session_id = $2",
        std::string(tenant), std::string(id));
    if (holder.empty()) {
      held_elsewhere =
          absl::NotFoundError(absl::StrCat("session \"sessions/", id, "\" does not exist"));
    } else {
      held_elsewhere = absl::UnavailableError(absl::StrFormat(
          "session \"sessions/%s\" is held by another replica (%s) for up to %.1f s more; retry "
          "then, or through the proxy, which routes it to that replica",
          std::string(id), holder[0][0].as<std::string>(), holder[0][1].as<double>()));
    }
    return absl::OkStatus();
  }));
  if (!held_elsewhere.ok()) return held_elsewhere;
  return epoch;
}

absl::Status PgStore::CreateSession(const StoredSession& session) {
  int64_t epoch = 0;
  std::chrono::steady_clock::time_point sent;
  RETURN_IF_ERROR(InTransaction("store the new session", [&](Transaction& txn) -> absl::Status {
    const pqxx::result inserted = txn.work.exec_params(
        "INSERT INTO disktune_sessions(tenant, id, spec, tunes_started) VALUES($1, $2, $3, $4) "
        "ON CONFLICT DO NOTHING",
        session.tenant, session.id, Blob(session.spec), session.tunes_started);
    if (inserted.affected_rows() == 0) {
      return absl::AlreadyExistsError(
          absl::StrCat("session \"sessions/", session.id, "\" is already stored"));
    }
    txn.work.exec_params(
        "INSERT INTO disktune_states(tenant, session_id, kind, revision, digest, data) "
        "VALUES($1, $2, $3, $4, $5, $6)",
        session.tenant, session.id, kKindInitial, session.initial.revision,
        static_cast<int64_t>(session.initial.digest), Blob(session.initial.bytes));
    sent = std::chrono::steady_clock::now();
    const pqxx::result lease = txn.work.exec_params(
        "INSERT INTO disktune_leases(tenant, session_id, owner, epoch, expires_at) "
        "VALUES($1, $2, $3, nextval('disktune_lease_epochs'), "
        "clock_timestamp() + make_interval(secs => $4)) RETURNING epoch",
        session.tenant, session.id, owner_, lease_seconds_);
    epoch = lease[0][0].as<int64_t>();
    return absl::OkStatus();
  }));
  const std::lock_guard<std::mutex> lock(mu_);
  held_[Key(session.tenant, session.id)] = {
      epoch, sent + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                        std::chrono::duration<double>(lease_seconds_))};
  return absl::OkStatus();
}

absl::Status PgStore::AppendRevision(absl::string_view tenant, absl::string_view id,
                                     const StoredRecord& record) {
  return InTransaction("store the revision", [&](Transaction& txn) -> absl::Status {
    RETURN_IF_ERROR(Fence(txn, tenant, id, record.lease_epoch, "store the revision"));
    const pqxx::result last = txn.work.exec_params(
        "SELECT max(revision) FROM (SELECT revision FROM disktune_revisions WHERE tenant = $1 AND "
        "session_id = $2 UNION ALL SELECT revision FROM disktune_states WHERE tenant = $1 AND "
        "session_id = $2) AS stored",
        std::string(tenant), std::string(id));
    if (last.empty() || last[0][0].is_null()) {
      return absl::NotFoundError(absl::StrCat("session \"sessions/", id, "\" is not stored"));
    }
    RETURN_IF_ERROR(CheckRevisionFollows(id, last[0][0].as<int64_t>(), record.revision));
    txn.work.exec_params(
        "INSERT INTO disktune_revisions(tenant, session_id, revision, digest, data) "
        "VALUES($1, $2, $3, $4, $5)",
        std::string(tenant), std::string(id), record.revision, static_cast<int64_t>(record.digest),
        Blob(record.bytes));
    return absl::OkStatus();
  });
}

absl::Status PgStore::WriteCheckpoint(absl::string_view tenant, absl::string_view id,
                                      const StoredRecord& record) {
  return InTransaction("store a checkpoint", [&](Transaction& txn) -> absl::Status {
    RETURN_IF_ERROR(Fence(txn, tenant, id, record.lease_epoch, "store a checkpoint"));
    txn.work.exec_params(
        "INSERT INTO disktune_states(tenant, session_id, kind, revision, digest, data) "
        "VALUES($1, $2, $3, $4, $5, $6) ON CONFLICT (tenant, session_id, kind) DO UPDATE SET "
        "revision = EXCLUDED.revision, digest = EXCLUDED.digest, data = EXCLUDED.data",
        std::string(tenant), std::string(id), kKindCheckpoint, record.revision,
        static_cast<int64_t>(record.digest), Blob(record.bytes));
    txn.work.exec_params(
        "DELETE FROM disktune_revisions WHERE tenant = $1 AND session_id = $2 AND revision <= $3",
        std::string(tenant), std::string(id), record.revision);
    return absl::OkStatus();
  });
}

absl::Status PgStore::SetTunesStarted(absl::string_view tenant, absl::string_view id,
                                      int64_t tunes_started) {
  return InTransaction("store the session's tune count", [&](Transaction& txn) -> absl::Status {
    RETURN_IF_ERROR(
        Fence(txn, tenant, id, HeldEpochLocked(tenant, id), "store the session's tune count"));
    txn.work.exec_params(
        "UPDATE disktune_sessions SET tunes_started = $3 WHERE tenant = $1 AND id = $2",
        std::string(tenant), std::string(id), tunes_started);
    return absl::OkStatus();
  });
}

absl::Status PgStore::DeleteSession(absl::string_view tenant, absl::string_view id) {
  return InTransaction("delete the stored session", [&](Transaction& txn) -> absl::Status {
    const pqxx::result stored = txn.work.exec_params(
        "SELECT 1 FROM disktune_sessions WHERE tenant = $1 AND id = $2 FOR UPDATE",
        std::string(tenant), std::string(id));
    if (stored.empty()) {
      return absl::NotFoundError(absl::StrCat("session \"sessions/", id, "\" is not stored"));
    }
    RETURN_IF_ERROR(
        Fence(txn, tenant, id, HeldEpochLocked(tenant, id), "delete the stored session"));
    // Its states, revisions and lease go with it (ON DELETE CASCADE).
    txn.work.exec_params("DELETE FROM disktune_sessions WHERE tenant = $1 AND id = $2",
                         std::string(tenant), std::string(id));
    held_.erase(Key(tenant, id));
    return absl::OkStatus();
  });
}

absl::StatusOr<StoredSession> PgStore::LoadSession(absl::string_view tenant, absl::string_view id) {
  StoredSession session;
  session.tenant = std::string(tenant);
  session.id = std::string(id);
  RETURN_IF_ERROR(InTransaction(absl::StrCat("read the stored session ", id),
                                [&](Transaction& txn) { return ReadSession(txn, session); }));
  return session;
}

absl::Status PgStore::ReadSession(Transaction& txn, StoredSession& session) {
  // One snapshot for the session's rows.
  txn.work.exec("SET TRANSACTION ISOLATION LEVEL REPEATABLE READ READ ONLY");
  const pqxx::result row = txn.work.exec_params(
      "SELECT spec, tunes_started FROM disktune_sessions WHERE tenant = $1 AND id = $2",
      session.tenant, session.id);
  if (row.empty()) {
    return absl::NotFoundError(absl::StrCat("session \"sessions/", session.id, "\" is not stored"));
  }
  session.spec = BytesOf(row[0][0]);
  session.tunes_started = row[0][1].as<int64_t>();
  for (const auto& state :
       txn.work.exec_params("SELECT kind, revision, digest, data FROM disktune_states "
                            "WHERE tenant = $1 AND session_id = $2",
                            session.tenant, session.id)) {
    StoredRecord record{state[1].as<int64_t>(), BytesOf(state[3]),
                        static_cast<uint64_t>(state[2].as<int64_t>())};
    if (state[0].as<int>() == kKindInitial) {
      session.initial = std::move(record);
    } else {
      session.checkpoint = std::move(record);
    }
  }
  for (const auto& revision :
       txn.work.exec_params("SELECT revision, digest, data FROM disktune_revisions "
                            "WHERE tenant = $1 AND session_id = $2 ORDER BY revision",
                            session.tenant, session.id)) {
    session.revisions.push_back({revision[0].as<int64_t>(), BytesOf(revision[2]),
                                 static_cast<uint64_t>(revision[1].as<int64_t>())});
  }
  return absl::OkStatus();
}

absl::Status PgStore::ReleaseLeases() {
  return InTransaction("release this replica's leases", [&](Transaction& txn) {
    txn.work.exec_params(
        "UPDATE disktune_leases SET expires_at = clock_timestamp() WHERE owner = $1", owner_);
    held_.clear();
    return absl::OkStatus();
  });
}

absl::Status PgStore::ForEachSession(const std::function<absl::Status(StoredSession)>& visit) {
  std::vector<Key> keys;
  RETURN_IF_ERROR(InTransaction("list the stored sessions", [&](Transaction& txn) {
    for (const auto& row :
         txn.work.exec("SELECT tenant, id FROM disktune_sessions ORDER BY tenant, id")) {
      keys.emplace_back(row[0].as<std::string>(), row[1].as<std::string>());
    }
    return absl::OkStatus();
  }));
  for (const auto& [tenant, id] : keys) {
    absl::StatusOr<StoredSession> session = LoadSession(tenant, id);
    if (absl::IsNotFound(session.status())) continue;  // deleted by another replica meanwhile
    if (!session.ok()) return session.status();
    RETURN_IF_ERROR(visit(*std::move(session)));
  }
  return absl::OkStatus();
}

}  // namespace disktune

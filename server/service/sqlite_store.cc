#include "server/service/sqlite_store.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <utility>

#include "absl/strings/str_cat.h"
#include "server/engine/base/status_macros.h"

namespace disktune {
namespace {

// PRAGMA application_id: "DTUN". A database without it (and not empty) is another program's.
constexpr int32_t kApplicationId = 0x4454554e;
// 2: sessions keyed by (tenant, id). 1 (keyed by id alone) is migrated at open.
constexpr int kSchemaVersion = 2;
constexpr int kKindInitial = 0;
constexpr int kKindCheckpoint = 1;

constexpr const char* kSchema = R"sql(
CREATE TABLE sessions(
  tenant TEXT NOT NULL,
  id TEXT NOT NULL,
  spec BLOB NOT NULL,
  tunes_started INTEGER NOT NULL DEFAULT 0,
  PRIMARY KEY(tenant, id));
CREATE TABLE states(
  tenant TEXT NOT NULL,
  session_id TEXT NOT NULL,
  kind INTEGER NOT NULL,
  revision INTEGER NOT NULL,
  digest INTEGER NOT NULL,
  data BLOB NOT NULL,
  PRIMARY KEY(tenant, session_id, kind),
  FOREIGN KEY(tenant, session_id) REFERENCES sessions(tenant, id));
CREATE TABLE revisions(
  tenant TEXT NOT NULL,
  session_id TEXT NOT NULL,
  revision INTEGER NOT NULL,
  digest INTEGER NOT NULL,
  data BLOB NOT NULL,
  PRIMARY KEY(tenant, session_id, revision),
  FOREIGN KEY(tenant, session_id) REFERENCES sessions(tenant, id));
)sql";

// Schema 1 to 2: the old tables aside, the new ones made, the rows copied with their session's
// tenant, the old tables dropped (children first, for the foreign keys).
constexpr const char* kMigrateFrom1Aside = R"sql(
ALTER TABLE revisions RENAME TO revisions_v1;
ALTER TABLE states RENAME TO states_v1;
ALTER TABLE sessions RENAME TO sessions_v1;
)sql";
constexpr const char* kMigrateFrom1Copy = R"sql(
INSERT INTO sessions(tenant, id, spec, tunes_started)
  SELECT tenant, id, spec, tunes_started FROM sessions_v1;
INSERT INTO states(tenant, session_id, kind, revision, digest, data)
  SELECT s.tenant, t.session_id, t.kind, t.revision, t.digest, t.data
  FROM states_v1 t JOIN sessions_v1 s ON s.id = t.session_id;
INSERT INTO revisions(tenant, session_id, revision, digest, data)
  SELECT s.tenant, r.session_id, r.revision, r.digest, r.data
  FROM revisions_v1 r JOIN sessions_v1 s ON s.id = r.session_id;
DROP TABLE revisions_v1;
DROP TABLE states_v1;
DROP TABLE sessions_v1;
)sql";

// A status for SQLite's result `rc` while doing `what`, with the code that says what to fix.
absl::Status SqliteStatus(sqlite3* db, int rc, absl::string_view what, absl::string_view path) {
  const char* message = db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  const int os_error = db != nullptr ? sqlite3_system_errno(db) : 0;
  const std::string detail =
      absl::StrCat(message, os_error != 0 ? absl::StrCat(": ", std::strerror(os_error)) : "");
  switch (rc & 0xff) {
    case SQLITE_FULL:
      return absl::ResourceExhaustedError(
          absl::StrCat("could not ", what, ": the data folder is full (", path, ": ", detail,
                       "); free space there or move --data-dir; nothing was changed"));
    case SQLITE_READONLY:
    case SQLITE_PERM:
    case SQLITE_CANTOPEN:
    case SQLITE_IOERR:
      return absl::UnavailableError(absl::StrCat("could not ", what, ": the data folder cannot be ",
                                                 "written (", path, ": ", detail,
                                                 "); nothing was changed"));
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return absl::UnavailableError(absl::StrCat("could not ", what, ": the database ", path,
                                                 " is locked by another process (", detail, ")"));
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
      return absl::DataLossError(
          absl::StrCat("could not ", what, ": the database ", path, " is damaged (", detail, ")"));
    default:
      return absl::InternalError(absl::StrCat("could not ", what, " in ", path, ": ", detail));
  }
}

// One prepared statement, finalized when it goes.
class Statement {
 public:
  Statement(sqlite3* db, const char* sql) : db_(db) {
    rc_ = sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr);
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  int rc() const { return rc_; }
  Statement& Bind(int column, absl::string_view text) {
    if (rc_ == SQLITE_OK) {
      rc_ =
          sqlite3_bind_text64(stmt_, column, text.data(), text.size(), SQLITE_STATIC, SQLITE_UTF8);
    }
    return *this;
  }
  Statement& BindBlob(int column, absl::string_view bytes) {
    // A zero-length blob, not NULL, for empty bytes.
    if (rc_ == SQLITE_OK) {
      rc_ = bytes.empty()
                ? sqlite3_bind_zeroblob(stmt_, column, 0)
                : sqlite3_bind_blob64(stmt_, column, bytes.data(), bytes.size(), SQLITE_STATIC);
    }
    return *this;
  }
  Statement& Bind(int column, int64_t value) {
    if (rc_ == SQLITE_OK) rc_ = sqlite3_bind_int64(stmt_, column, value);
    return *this;
  }
  // SQLITE_ROW, SQLITE_DONE or an error.
  int Step() {
    if (rc_ != SQLITE_OK && rc_ != SQLITE_ROW && rc_ != SQLITE_DONE) return rc_;
    rc_ = sqlite3_step(stmt_);
    return rc_;
  }
  int64_t Int(int column) const { return sqlite3_column_int64(stmt_, column); }
  sqlite3_stmt* stmt() const { return stmt_; }
  std::string Bytes(int column) const {
    const void* data = sqlite3_column_blob(stmt_, column);
    const int size = sqlite3_column_bytes(stmt_, column);
    return data == nullptr ? std::string() : std::string(static_cast<const char*>(data), size);
  }

 private:
  sqlite3* const db_;
  sqlite3_stmt* stmt_ = nullptr;
  int rc_ = SQLITE_OK;
};

int Exec(sqlite3* db, const char* sql) { return sqlite3_exec(db, sql, nullptr, nullptr, nullptr); }

// The single integer a PRAGMA returns, or an error code.
int PragmaInt(sqlite3* db, const char* sql, int64_t* value) {
  Statement statement(db, sql);
  const int rc = statement.Step();
  if (rc == SQLITE_ROW) {
    *value = statement.Int(0);
    return SQLITE_OK;
  }
  return rc == SQLITE_DONE ? SQLITE_ERROR : rc;
}

}  // namespace

absl::StatusOr<std::unique_ptr<SqliteStore>> SqliteStore::Open(const std::string& data_dir,
                                                               FsyncMode fsync) {
  std::error_code error;
  std::filesystem::create_directories(data_dir, error);
  if (error || !std::filesystem::is_directory(data_dir)) {
    return absl::UnavailableError(absl::StrCat(
        "the data folder ", data_dir, " could not be created or is not a folder",
        error ? absl::StrCat(" (", error.message(), ")") : "",
        "; give --data-dir a writable folder, or --data-dir '' to keep sessions in memory only"));
  }
  const std::string lock_path = (std::filesystem::path(data_dir) / "LOCK").string();
  const int lock_fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd < 0) {
    return absl::UnavailableError(absl::StrCat("the data folder ", data_dir, " cannot be written (",
                                               lock_path, ": ", std::strerror(errno),
                                               "); give --data-dir a "
                                               "writable folder"));
  }
  if (::flock(lock_fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(lock_fd);
    return absl::UnavailableError(
        absl::StrCat("the data folder ", data_dir, " is in use by another disktuned (", lock_path,
                     " is locked); stop it or give this server another --data-dir"));
  }
  const std::string path = (std::filesystem::path(data_dir) / "sessions.db").string();
  sqlite3* db = nullptr;
  int rc = sqlite3_open_v2(
      path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr);
  // From here on the store owns the connection and the lock, and closes them on failure.
  std::unique_ptr<SqliteStore> store(new SqliteStore(path, fsync, db, lock_fd));
  if (rc != SQLITE_OK) return SqliteStatus(db, rc, "open the session database", path);
  sqlite3_extended_result_codes(db, 1);

  int64_t application_id = 0, user_version = 0, tables = 0;
  rc = PragmaInt(db, "PRAGMA application_id", &application_id);
  if (rc == SQLITE_OK) rc = PragmaInt(db, "PRAGMA user_version", &user_version);
  if (rc == SQLITE_OK) {
    rc = PragmaInt(db, "SELECT count(*) FROM sqlite_schema", &tables);
  }
  if ((rc & 0xff) == SQLITE_NOTADB) {
    return absl::FailedPreconditionError(
        absl::StrCat(path,
                     " is not a SQLite database (damaged, or another program's file); move it away "
                     "(sessions in it are lost) or give --data-dir another folder"));
  }
  if (rc != SQLITE_OK) return SqliteStatus(db, rc, "read the session database", path);
  if (application_id != kApplicationId && (application_id != 0 || tables != 0)) {
    return absl::FailedPreconditionError(
        absl::StrCat(path, " is another program's SQLite database (application_id ", application_id,
                     ", not disktune's); give --data-dir a folder of its own"));
  }
  if (application_id == kApplicationId && user_version > kSchemaVersion) {
    return absl::FailedPreconditionError(absl::StrCat(
        path, " was written by a newer disktuned (schema ", user_version, ", this one reads ",
        kSchemaVersion, "); run that version, or give --data-dir another folder"));
  }

  // Structural damage (a corrupted page) shows here, before any session is read.
  {
    Statement check(db, "PRAGMA quick_check(5)");
    std::string problems;
    for (rc = check.Step(); rc == SQLITE_ROW; rc = check.Step()) {
      const std::string line = check.Bytes(0);
      if (line != "ok") absl::StrAppend(&problems, problems.empty() ? "" : "; ", line);
    }
    if (rc != SQLITE_DONE) {
      if ((rc & 0xff) == SQLITE_NOTADB || (rc & 0xff) == SQLITE_CORRUPT) {
        return absl::DataLossError(absl::StrCat(
            "the session database ", path, " is damaged (", sqlite3_errmsg(db),
            "); restore it from a backup, or move it away to start empty (its sessions are lost)"));
      }
      return SqliteStatus(db, rc, "check the session database", path);
    }
    if (!problems.empty()) {
      return absl::DataLossError(absl::StrCat(
          "the session database ", path, " is damaged (SQLite's quick_check: ", problems,
          "); restore it from a backup, or move it away to start empty (its sessions are lost)"));
    }
  }

  // WAL: a commit appends to the log, readers never block the writer.
  {
    Statement wal(db, "PRAGMA journal_mode=WAL");
    rc = wal.Step();
    if (rc != SQLITE_ROW || wal.Bytes(0) != "wal") {
      return rc == SQLITE_ROW ? absl::UnavailableError(absl::StrCat(
                                    "could not put ", path, " in WAL mode (", wal.Bytes(0), ")"))
                              : SqliteStatus(db, rc, "put the session database in WAL mode", path);
    }
  }
  rc = Exec(db,
            fsync == FsyncMode::kAlways ? "PRAGMA synchronous=FULL" : "PRAGMA synchronous=NORMAL");
  if (rc == SQLITE_OK) rc = Exec(db, "PRAGMA foreign_keys=ON");
  if (rc != SQLITE_OK) return SqliteStatus(db, rc, "configure the session database", path);

  // A new database gets the schema; every start writes once, so that a read-only folder is an
  // error now rather than at the first create.
  RETURN_IF_ERROR(store->InTransaction("write the session database", [&]() -> absl::Status {
    int step = SQLITE_OK;
    if (application_id == 0) {
      step = Exec(db, kSchema);
      if (step == SQLITE_OK) {
        step = Exec(db, absl::StrCat("PRAGMA application_id=", kApplicationId).c_str());
      }
    } else if (user_version == 1) {
      step = Exec(db, kMigrateFrom1Aside);
      if (step == SQLITE_OK) step = Exec(db, kSchema);
      if (step == SQLITE_OK) step = Exec(db, kMigrateFrom1Copy);
    }
    if (step == SQLITE_OK) {
      step = Exec(db, absl::StrCat("PRAGMA user_version=", kSchemaVersion).c_str());
    }
    if (step != SQLITE_OK) return SqliteStatus(db, step, "write the session database", path);
    return absl::OkStatus();
  }));
  return store;
}

SqliteStore::SqliteStore(std::string path, FsyncMode fsync, sqlite3* db, int lock_fd)
    : path_(std::move(path)), fsync_(fsync), db_(db), lock_fd_(lock_fd) {}

SqliteStore::~SqliteStore() {
  sqlite3_close_v2(db_);
  ::close(lock_fd_);
}

std::string SqliteStore::Describe() const {
  return absl::StrCat("SQLite ", path_, " (WAL, --fsync ",
                      fsync_ == FsyncMode::kAlways ? "always" : "normal", ")");
}

absl::Status SqliteStore::InTransaction(absl::string_view what,
                                        const std::function<absl::Status()>& body) {
  const std::lock_guard<std::mutex> lock(mu_);
  int rc = Exec(db_, "BEGIN IMMEDIATE");
  if (rc != SQLITE_OK) return SqliteStatus(db_, rc, what, path_);
  absl::Status status = body();
  if (status.ok()) {
    rc = Exec(db_, "COMMIT");
    if (rc != SQLITE_OK) status = SqliteStatus(db_, rc, what, path_);
  }
  // SQLite may have rolled back already (a full disk does); otherwise roll back here.
  if (!status.ok() && sqlite3_get_autocommit(db_) == 0) Exec(db_, "ROLLBACK");
  return status;
}

absl::Status SqliteStore::CreateSession(const StoredSession& session) {
  return InTransaction("store the new session", [&]() -> absl::Status {
    Statement insert(db_, "INSERT INTO sessions(tenant, id, spec, tunes_started) VALUES(?,?,?,?)");
    insert.Bind(1, session.tenant).Bind(2, session.id).BindBlob(3, session.spec);
    insert.Bind(4, session.tunes_started);
    int rc = insert.Step();
    if ((rc & 0xff) == SQLITE_CONSTRAINT) {
      return absl::AlreadyExistsError(
          absl::StrCat("session \"sessions/", session.id, "\" is already stored"));
    }
    if (rc != SQLITE_DONE) return SqliteStatus(db_, rc, "store the new session", path_);
    Statement state(db_,
                    "INSERT INTO states(tenant, session_id, kind, revision, digest, data) "
                    "VALUES(?,?,?,?,?,?)");
    state.Bind(1, session.tenant).Bind(2, session.id).Bind(3, int64_t{kKindInitial});
    state.Bind(4, session.initial.revision).Bind(5, static_cast<int64_t>(session.initial.digest));
    state.BindBlob(6, session.initial.bytes);
    rc = state.Step();
    if (rc != SQLITE_DONE) return SqliteStatus(db_, rc, "store the new session's points", path_);
    return absl::OkStatus();
  });
}

absl::Status SqliteStore::AppendRevision(absl::string_view tenant, absl::string_view id,
                                         const StoredRecord& record) {
  return InTransaction("store the revision", [&]() -> absl::Status {
    // The last revision stored: the newest change log, else the checkpoint or initial state.
    Statement last(
        db_,
        "SELECT max(revision) FROM (SELECT revision FROM revisions WHERE tenant = ?1 AND "
        "session_id = ?2 UNION ALL SELECT revision FROM states WHERE tenant = ?1 AND "
        "session_id = ?2)");
    last.Bind(1, tenant).Bind(2, id);
    int rc = last.Step();
    if (rc != SQLITE_ROW) return SqliteStatus(db_, rc, "read the session's last revision", path_);
    if (sqlite3_column_type(last.stmt(), 0) == SQLITE_NULL) {
      return absl::NotFoundError(absl::StrCat("session \"sessions/", id, "\" is not stored"));
    }
    RETURN_IF_ERROR(CheckRevisionFollows(id, last.Int(0), record.revision));
    Statement insert(db_,
                     "INSERT INTO revisions(tenant, session_id, revision, digest, data) "
                     "VALUES(?,?,?,?,?)");
    insert.Bind(1, tenant).Bind(2, id).Bind(3, record.revision);
    insert.Bind(4, static_cast<int64_t>(record.digest)).BindBlob(5, record.bytes);
    rc = insert.Step();
    if (rc != SQLITE_DONE) return SqliteStatus(db_, rc, "store the revision", path_);
    return absl::OkStatus();
  });
}

absl::Status SqliteStore::WriteCheckpoint(absl::string_view tenant, absl::string_view id,
                                          const StoredRecord& record) {
  return InTransaction("store a checkpoint", [&]() -> absl::Status {
    Statement upsert(
        db_,
        "INSERT OR REPLACE INTO states(tenant, session_id, kind, revision, digest, data) "
        "VALUES(?,?,?,?,?,?)");
    upsert.Bind(1, tenant).Bind(2, id).Bind(3, int64_t{kKindCheckpoint});
    upsert.Bind(4, record.revision).Bind(5, static_cast<int64_t>(record.digest));
    upsert.BindBlob(6, record.bytes);
    int rc = upsert.Step();
    if (rc != SQLITE_DONE) return SqliteStatus(db_, rc, "store a checkpoint", path_);
    Statement drop(db_,
                   "DELETE FROM revisions WHERE tenant = ? AND session_id = ? AND revision <= ?");
    drop.Bind(1, tenant).Bind(2, id).Bind(3, record.revision);
    rc = drop.Step();
    if (rc != SQLITE_DONE)
      return SqliteStatus(db_, rc, "drop the revisions of a checkpoint", path_);
    return absl::OkStatus();
  });
}

absl::Status SqliteStore::SetTunesStarted(absl::string_view tenant, absl::string_view id,
                                          int64_t tunes_started) {
  return InTransaction("store the session's tune count", [&]() -> absl::Status {
    Statement update(db_, "UPDATE sessions SET tunes_started = ? WHERE tenant = ? AND id = ?");
    update.Bind(1, tunes_started).Bind(2, tenant).Bind(3, id);
    const int rc = update.Step();
    if (rc != SQLITE_DONE) return SqliteStatus(db_, rc, "store the session's tune count", path_);
    return absl::OkStatus();
  });
}

absl::Status SqliteStore::DeleteSession(absl::string_view tenant, absl::string_view id) {
  return InTransaction("delete the stored session", [&]() -> absl::Status {
    for (const char* sql : {"DELETE FROM revisions WHERE tenant = ? AND session_id = ?",
                            "DELETE FROM states WHERE tenant = ? AND session_id = ?",
                            "DELETE FROM sessions WHERE tenant = ? AND id = ?"}) {
      Statement erase(db_, sql);
      erase.Bind(1, tenant).Bind(2, id);
      const int rc = erase.Step();
      if (rc != SQLITE_DONE) return SqliteStatus(db_, rc, "delete the stored session", path_);
    }
    if (sqlite3_changes(db_) == 0) {
      return absl::NotFoundError(absl::StrCat("session \"sessions/", id, "\" is not stored"));
    }
    return absl::OkStatus();
  });
}

absl::Status SqliteStore::ForEachSession(const std::function<absl::Status(StoredSession)>& visit) {
  // The keys first, then each session on its own: a visit may take long (a verification) and
  // must not hold a read transaction open all along.
  std::vector<std::pair<std::string, std::string>> keys;
  {
    const std::lock_guard<std::mutex> lock(mu_);
    Statement list(db_, "SELECT tenant, id FROM sessions ORDER BY tenant, id");
    int rc = list.Step();
    for (; rc == SQLITE_ROW; rc = list.Step()) keys.emplace_back(list.Bytes(0), list.Bytes(1));
    if (rc != SQLITE_DONE) return SqliteStatus(db_, rc, "list the stored sessions", path_);
  }
  for (const auto& [tenant, id] : keys) {
    StoredSession session;
    {
      const std::lock_guard<std::mutex> lock(mu_);
      ASSIGN_OR_RETURN(session, ReadSessionLocked(tenant, id));
    }
    RETURN_IF_ERROR(visit(std::move(session)));
  }
  return absl::OkStatus();
}

absl::StatusOr<StoredSession> SqliteStore::LoadSession(absl::string_view tenant,
                                                       absl::string_view id) {
  const std::lock_guard<std::mutex> lock(mu_);
  return ReadSessionLocked(tenant, id);
}

absl::StatusOr<StoredSession> SqliteStore::ReadSessionLocked(absl::string_view tenant,
                                                             absl::string_view id) {
  StoredSession session;
  session.tenant = std::string(tenant);
  session.id = std::string(id);
  const auto read_error = [&](int rc) {
    return SqliteStatus(db_, rc, absl::StrCat("read the stored session ", id), path_);
  };
  // One read transaction: the session's rows as of one commit.
  Exec(db_, "BEGIN");
  Statement row(db_, "SELECT spec, tunes_started FROM sessions WHERE tenant = ? AND id = ?");
  row.Bind(1, tenant).Bind(2, id);
  int rc = row.Step();
  if (rc != SQLITE_ROW) {
    Exec(db_, "ROLLBACK");
    if (rc == SQLITE_DONE) {
      return absl::NotFoundError(absl::StrCat("session \"sessions/", id, "\" is not stored"));
    }
    return read_error(rc);
  }
  session.spec = row.Bytes(0);
  session.tunes_started = row.Int(1);
  Statement states(db_,
                   "SELECT kind, revision, digest, data FROM states WHERE tenant = ? AND "
                   "session_id = ?");
  states.Bind(1, tenant).Bind(2, id);
  for (rc = states.Step(); rc == SQLITE_ROW; rc = states.Step()) {
    StoredRecord record{states.Int(1), states.Bytes(3), static_cast<uint64_t>(states.Int(2))};
    if (states.Int(0) == kKindInitial) {
      session.initial = std::move(record);
    } else {
      session.checkpoint = std::move(record);
    }
  }
  if (rc != SQLITE_DONE) {
    Exec(db_, "ROLLBACK");
    return read_error(rc);
  }
  Statement revisions(db_,
                      "SELECT revision, digest, data FROM revisions WHERE tenant = ? AND "
                      "session_id = ? ORDER BY revision");
  revisions.Bind(1, tenant).Bind(2, id);
  for (rc = revisions.Step(); rc == SQLITE_ROW; rc = revisions.Step()) {
    session.revisions.push_back(
        {revisions.Int(0), revisions.Bytes(2), static_cast<uint64_t>(revisions.Int(1))});
  }
  Exec(db_, "ROLLBACK");
  if (rc != SQLITE_DONE) return read_error(rc);
  return session;
}

}  // namespace disktune

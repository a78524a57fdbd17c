// The embedded durable store: one SQLite database (Debian's libsqlite3) in WAL mode,
// DATA_DIR/sessions.db, used by this process alone (DATA_DIR/LOCK). Every write is one
// transaction. With FsyncMode::kNormal a commit is in the write-ahead log when it returns: a crash
// of the process loses nothing, a power loss may lose the last commits (SQLite's
// synchronous=NORMAL: the log is synced at its checkpoints). With kAlways every commit is synced
// to the disk before it returns (synchronous=FULL), at the cost of an fsync a commit.
#ifndef DISKTUNE_SERVER_SERVICE_SQLITE_STORE_H_
#define DISKTUNE_SERVER_SERVICE_SQLITE_STORE_H_

#include <memory>
#include <mutex>
#include <string>

#include "absl/status/statusor.h"
#include "server/service/durable_store.h"

struct sqlite3;

namespace disktune {

enum class FsyncMode { kNormal, kAlways };

class SqliteStore final : public DurableStore {
 public:
  // Opens (or creates) DATA_DIR/sessions.db, creating DATA_DIR if needed. A clear error, never a
  // crash, for a folder that cannot be created or written (UNAVAILABLE), one another process uses
  // (UNAVAILABLE), a file that is not a SQLite database or is another program's
  // (FAILED_PRECONDITION), and a database that fails SQLite's structural check (DATA_LOSS).
  static absl::StatusOr<std::unique_ptr<SqliteStore>> Open(const std::string& data_dir,
                                                           FsyncMode fsync);
  ~SqliteStore() override;
  SqliteStore(const SqliteStore&) = delete;
  SqliteStore& operator=(const SqliteStore&) = delete;

  bool durable() const override { return true; }
  std::string Describe() const override;
  absl::Status CreateSession(const StoredSession& session) override;
  absl::Status AppendRevision(absl::string_view tenant, absl::string_view id,
                              const StoredRecord& record) override;
  absl::Status WriteCheckpoint(absl::string_view tenant, absl::string_view id,
                               const StoredRecord& record) override;
  absl::Status SetTunesStarted(absl::string_view tenant, absl::string_view id,
                               int64_t tunes_started) override;
  absl::Status DeleteSession(absl::string_view tenant, absl::string_view id) override;
  absl::Status ForEachSession(const std::function<absl::Status(StoredSession)>& visit) override;
  absl::StatusOr<StoredSession> LoadSession(absl::string_view tenant,
                                            absl::string_view id) override;

  const std::string& path() const { return path_; }

 private:
  SqliteStore(std::string path, FsyncMode fsync, sqlite3* db, int lock_fd);
  // Runs `body` in one write transaction, rolled back when it fails.
  absl::Status InTransaction(absl::string_view what, const std::function<absl::Status()>& body);
  // One session's rows, in one read transaction; under mu_.
  absl::StatusOr<StoredSession> ReadSessionLocked(absl::string_view tenant, absl::string_view id);

  const std::string path_;
  const FsyncMode fsync_;
  std::mutex mu_;      // one writer at a time on the connection
  sqlite3* const db_;  // guarded by mu_
  const int lock_fd_;
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_SQLITE_STORE_H_

#include "server/service/durable_store.h"

#include "server/service/pg_store.h"
#include "server/service/server_options.h"
#include "server/service/sqlite_store.h"

namespace disktune {

absl::Status CheckRevisionFollows(absl::string_view id, int64_t last, int64_t revision) {
  if (revision == last + 1) return absl::OkStatus();
  return absl::FailedPreconditionError(
      absl::StrCat("revision ", revision, " of session \"sessions/", id,
                   "\" does not follow the last one stored, ", last));
}

absl::StatusOr<std::unique_ptr<DurableStore>> OpenDurableStore(const ServerOptions& options) {
  if (!options.store.empty()) {
    absl::StatusOr<std::unique_ptr<PgStore>> store =
        PgStore::Open({options.store, options.lease_seconds, ""});
    if (!store.ok()) return store.status();
    return std::unique_ptr<DurableStore>(*std::move(store));
  }
  if (options.data_dir.empty()) return std::make_unique<VolatileStore>();
  absl::StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(
      options.data_dir, options.fsync == "always" ? FsyncMode::kAlways : FsyncMode::kNormal);
  if (!store.ok()) return store.status();
  return std::unique_ptr<DurableStore>(*std::move(store));
}

}  // namespace disktune

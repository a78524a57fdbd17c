#include "server/service/timed_store.h"

#include <chrono>
#include <utility>

namespace disktune {

TimedStore::TimedStore(std::unique_ptr<DurableStore> store, absl::string_view label,
                       ServerMetrics& metrics)
    : store_(std::move(store)), label_(label), metrics_(metrics) {}

template <typename F>
auto TimedStore::Timed(absl::string_view operation, F&& op) {
  const auto start = std::chrono::steady_clock::now();
  auto result = op();
  metrics_.StoreLatency(label_, operation)
      .Observe(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return result;
}

absl::StatusOr<int64_t> TimedStore::AcquireLease(absl::string_view tenant, absl::string_view id) {
  return Timed("lease", [&] { return store_->AcquireLease(tenant, id); });
}

absl::Status TimedStore::CreateSession(const StoredSession& session) {
  return Timed("create", [&] { return store_->CreateSession(session); });
}

absl::Status TimedStore::AppendRevision(absl::string_view tenant, absl::string_view id,
                                        const StoredRecord& record) {
  return Timed("commit", [&] { return store_->AppendRevision(tenant, id, record); });
}

absl::Status TimedStore::WriteCheckpoint(absl::string_view tenant, absl::string_view id,
                                         const StoredRecord& record) {
  return Timed("checkpoint", [&] { return store_->WriteCheckpoint(tenant, id, record); });
}

absl::Status TimedStore::SetTunesStarted(absl::string_view tenant, absl::string_view id,
                                         int64_t tunes_started) {
  return Timed("tunes_started", [&] { return store_->SetTunesStarted(tenant, id, tunes_started); });
}

absl::Status TimedStore::DeleteSession(absl::string_view tenant, absl::string_view id) {
  return Timed("delete", [&] { return store_->DeleteSession(tenant, id); });
}

absl::Status TimedStore::ForEachSession(const std::function<absl::Status(StoredSession)>& visit) {
  // The whole walk, visits (rebuild and verify) included: what a restart waits for.
  return Timed("restore", [&] { return store_->ForEachSession(visit); });
}

absl::Status TimedStore::ReleaseLeases() {
  return Timed("release", [&] { return store_->ReleaseLeases(); });
}

absl::StatusOr<StoredSession> TimedStore::LoadSession(absl::string_view tenant,
                                                      absl::string_view id) {
  return Timed("load", [&] { return store_->LoadSession(tenant, id); });
}

}  // namespace disktune

// A DurableStore that times every operation of the store it wraps into the server's metrics
// (disktune_store_operation_duration_seconds{store, operation}): the store latency of README
// "Metrics". It changes nothing else; the wrapped store's results are returned as they are.
#ifndef DISKTUNE_SERVER_SERVICE_TIMED_STORE_H_
#define DISKTUNE_SERVER_SERVICE_TIMED_STORE_H_

#include <functional>
#include <memory>
#include <string>

#include "absl/strings/string_view.h"
#include "server/service/durable_store.h"
#include "server/service/server_metrics.h"

namespace disktune {

class TimedStore final : public DurableStore {
 public:
  // `label` names the store in the metric ("sqlite", "postgresql"); `metrics` must outlive this.
  TimedStore(std::unique_ptr<DurableStore> store, absl::string_view label, ServerMetrics& metrics);

  bool durable() const override { return store_->durable(); }
  std::string Describe() const override { return store_->Describe(); }
  bool shared() const override { return store_->shared(); }
  absl::StatusOr<int64_t> AcquireLease(absl::string_view tenant, absl::string_view id) override;
  absl::Status CreateSession(const StoredSession& session) override;
  absl::Status AppendRevision(absl::string_view tenant, absl::string_view id,
                              const StoredRecord& record) override;
  absl::Status WriteCheckpoint(absl::string_view tenant, absl::string_view id,
                               const StoredRecord& record) override;
  absl::Status SetTunesStarted(absl::string_view tenant, absl::string_view id,
                               int64_t tunes_started) override;
  absl::Status DeleteSession(absl::string_view tenant, absl::string_view id) override;
  absl::Status ForEachSession(const std::function<absl::Status(StoredSession)>& visit) override;
  absl::Status ReleaseLeases() override;
  absl::StatusOr<StoredSession> LoadSession(absl::string_view tenant,
                                            absl::string_view id) override;

 private:
  // Runs `op` and observes its seconds into the histogram of `operation`.
  template <typename F>
  auto Timed(absl::string_view operation, F&& op);

  const std::unique_ptr<DurableStore> store_;
  const std::string label_;
  ServerMetrics& metrics_;
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_TIMED_STORE_H_

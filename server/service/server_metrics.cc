#include "server/service/server_metrics.h"

#include <unistd.h>

#include <exception>
#include <fstream>
#include <mutex>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "prometheus/collectable.h"
#include "prometheus/counter.h"
#include "prometheus/gauge.h"
#include "prometheus/metric_family.h"
#include "prometheus/text_serializer.h"
#include "server/service/rpc_metrics.h"

namespace disktune {

// Refreshes the held figures from the service, then hands out the whole registry: a scrape
// sees figures of its own moment without the service pushing them on every change.
class ServerMetrics::Collector final : public prometheus::Collectable {
 public:
  Collector(std::shared_ptr<prometheus::Registry> registry, std::function<HeldFigures()> figures)
      : registry_(std::move(registry)),
        figures_(std::move(figures)),
        sessions_(Gauge("disktune_sessions", "Sessions held")),
        disks_(Gauge("disktune_disks", "Disks held by all sessions")),
        reserved_(Gauge("disktune_memory_reserved_bytes",
                        "Memory budget reserved now: sessions held and calls in flight, by the "
                        "engine's estimates")),
        budget_(Gauge("disktune_memory_budget_bytes", "The memory budget (--max-memory-bytes)")),
        resident_(Gauge("process_resident_memory_bytes", "Resident memory of the process")),
        tune_changes_(prometheus::BuildCounter()
                          .Name("disktune_tune_changes_total")
                          .Help("Disk changes (injections and ejections) applied by Tunes; its "
                                "rate is the tune throughput in changes/s")
                          .Register(*registry_)
                          .Add({})) {}

  std::vector<prometheus::MetricFamily> Collect() const override {
    {
      const std::lock_guard<std::mutex> lock(mu_);  // two scrapes at once count changes once
      const HeldFigures figures = figures_();
      sessions_.Set(static_cast<double>(figures.sessions));
      disks_.Set(static_cast<double>(figures.disks));
      reserved_.Set(static_cast<double>(figures.memory_reserved_bytes));
      budget_.Set(static_cast<double>(figures.memory_budget_bytes));
      resident_.Set(static_cast<double>(ResidentMemoryBytes()));
      const double changes = static_cast<double>(figures.tune_changes);
      if (changes > tune_changes_.Value()) tune_changes_.Increment(changes - tune_changes_.Value());
    }
    return registry_->Collect();
  }

 private:
  prometheus::Gauge& Gauge(const std::string& name, const std::string& help) {
    return prometheus::BuildGauge().Name(name).Help(help).Register(*registry_).Add({});
  }

  const std::shared_ptr<prometheus::Registry> registry_;
  const std::function<HeldFigures()> figures_;
  mutable std::mutex mu_;
  prometheus::Gauge& sessions_;
  prometheus::Gauge& disks_;
  prometheus::Gauge& reserved_;
  prometheus::Gauge& budget_;
  prometheus::Gauge& resident_;
  prometheus::Counter& tune_changes_;
};

const prometheus::Histogram::BucketBoundaries& StoreLatencyBuckets() {
  static const auto* const kBuckets = new prometheus::Histogram::BucketBoundaries{
      0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 10};
  return *kBuckets;
}

ServerMetrics::ServerMetrics(std::function<HeldFigures()> figures)
    : registry_(std::make_shared<prometheus::Registry>()),
      store_latency_(prometheus::BuildHistogram()
                         .Name("disktune_store_operation_duration_seconds")
                         .Help("Time of a session store's operation, by store and operation "
                               "(empty until a store reports)")
                         .Register(*registry_)),
      collector_(std::make_shared<Collector>(registry_, std::move(figures))) {}

ServerMetrics::~ServerMetrics() = default;

std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>
ServerMetrics::RpcInterceptorFactory() {
  return std::make_unique<RpcMetricsFactory>(*registry_);
}

prometheus::Histogram& ServerMetrics::StoreLatency(absl::string_view store,
                                                   absl::string_view operation) {
  return store_latency_.Add({{"store", std::string(store)}, {"operation", std::string(operation)}},
                            StoreLatencyBuckets());
}

std::string ServerMetrics::Scrape() const {
  return prometheus::TextSerializer().Serialize(collector_->Collect());
}

absl::StatusOr<int> ServerMetrics::Serve(const std::string& address) {
  if (exposer_ != nullptr) return absl::FailedPreconditionError("metrics are already served");
  try {
    exposer_ = std::make_unique<prometheus::Exposer>(address, /*num_threads=*/1);
  } catch (const std::exception& e) {
    return absl::UnavailableError(absl::StrCat("cannot serve metrics on ", address,
                                               " (address in use or malformed?): ", e.what()));
  }
  exposer_->RegisterCollectable(collector_);
  const std::vector<int> ports = exposer_->GetListeningPorts();
  if (ports.empty()) return absl::UnavailableError("the metrics endpoint reports no port");
  return ports.front();
}

int64_t ResidentMemoryBytes() {
  std::ifstream statm("/proc/self/statm");
  int64_t size_pages = 0;
  int64_t resident_pages = 0;
  if (!(statm >> size_pages >> resident_pages)) return 0;
  return resident_pages * static_cast<int64_t>(sysconf(_SC_PAGESIZE));
}

}  // namespace disktune

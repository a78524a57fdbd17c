// The server's Prometheus metrics and the HTTP endpoint that serves them (--metrics-address):
// the RPC families (rpc_metrics.h), what the server holds (read from the service at each
// scrape, so nothing on a call's path updates them), the process's resident memory, and the
// session stores' latency. Names and meanings: README "Metrics".
#ifndef DISKTUNE_SERVER_SERVICE_SERVER_METRICS_H_
#define DISKTUNE_SERVER_SERVICE_SERVER_METRICS_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "grpcpp/support/server_interceptor.h"
#include "prometheus/exposer.h"
#include "prometheus/histogram.h"
#include "prometheus/registry.h"

namespace disktune {

// What the server holds now, and what Tunes have done since it started.
struct HeldFigures {
  int64_t sessions = 0;
  int64_t disks = 0;
  int64_t memory_reserved_bytes = 0;  // the memory budget's in_use(): sessions and calls
  int64_t memory_budget_bytes = 0;    // its limit (--max-memory-bytes)
  int64_t tune_changes = 0;           // disk changes applied by Tunes (a counter: never falls)
};

// Latency buckets (seconds) of a store operation: from a cached read to a large write.
const prometheus::Histogram::BucketBoundaries& StoreLatencyBuckets();

class ServerMetrics {
 public:
  // `figures` is called at each scrape, from the endpoint's threads; it must be thread-safe and
  // stay callable while this object lives.
  explicit ServerMetrics(std::function<HeldFigures()> figures);
  ServerMetrics(const ServerMetrics&) = delete;
  ServerMetrics& operator=(const ServerMetrics&) = delete;
  ~ServerMetrics();

  // For grpc::ServerBuilder: counts every RPC into these metrics. This object must outlive the
  // server.
  std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> RpcInterceptorFactory();

  // The histogram a session store observes one operation's seconds into (`store`: "sqlite",
  // "postgresql"; `operation`: "load", "commit", ...). The family is exposed, empty, until then.
  prometheus::Histogram& StoreLatency(absl::string_view store, absl::string_view operation);

  // The text exposition a scrape gets now.
  std::string Scrape() const;

  // Serves GET /metrics over HTTP on `address` (HOST:PORT; port 0 picks a free one) until this
  // object is destroyed; the bound port, or UNAVAILABLE when it cannot listen there. Once only.
  absl::StatusOr<int> Serve(const std::string& address);

 private:
  class Collector;

  const std::shared_ptr<prometheus::Registry> registry_;
  prometheus::Family<prometheus::Histogram>& store_latency_;
  const std::shared_ptr<Collector> collector_;
  std::unique_ptr<prometheus::Exposer> exposer_;  // last: stops before what it serves goes
};

// The resident set of this process (/proc/self/statm), in bytes; 0 where it cannot be read.
int64_t ResidentMemoryBytes();

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_SERVER_METRICS_H_

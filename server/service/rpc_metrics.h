// RPC counts, errors, latency and calls in flight, by method and code: a gRPC server interceptor,
// so that every service (ours, health, reflection) is counted the same way and no handler has to
// remember to. Labels are bounded: a method this program does not implement counts as
// service="unknown", method="unknown" (a client cannot grow the series).
#ifndef DISKTUNE_SERVER_SERVICE_RPC_METRICS_H_
#define DISKTUNE_SERVER_SERVICE_RPC_METRICS_H_

#include <string>
#include <utility>

#include "grpcpp/support/server_interceptor.h"
#include "prometheus/counter.h"
#include "prometheus/family.h"
#include "prometheus/gauge.h"
#include "prometheus/histogram.h"
#include "prometheus/registry.h"

namespace disktune {

// Latency buckets (seconds): from a health check to a ten-minute Tune.
const prometheus::Histogram::BucketBoundaries& RpcLatencyBuckets();

class RpcMetricsFactory final : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  // Registers the families in `registry`, which must outlive this factory and the server.
  explicit RpcMetricsFactory(prometheus::Registry& registry);

  grpc::experimental::Interceptor* CreateServerInterceptor(
      grpc::experimental::ServerRpcInfo* info) override;

  // "/pkg.Service/Method" -> {service, method}; {"unknown", "unknown"} for other services.
  static std::pair<std::string, std::string> Labels(const std::string& full_method);

 private:
  prometheus::Family<prometheus::Counter>& handled_;
  prometheus::Family<prometheus::Counter>& errors_;
  prometheus::Family<prometheus::Histogram>& latency_;
  prometheus::Family<prometheus::Gauge>& in_flight_;
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_RPC_METRICS_H_

#include "server/service/rpc_metrics.h"

#include <chrono>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "google/protobuf/descriptor.h"

namespace disktune {
namespace {

using grpc::experimental::InterceptionHookPoints;

class RpcMetricsInterceptor final : public grpc::experimental::Interceptor {
 public:
  RpcMetricsInterceptor(prometheus::Family<prometheus::Counter>& handled,
                        prometheus::Family<prometheus::Counter>& errors,
                        prometheus::Family<prometheus::Histogram>& latency,
                        prometheus::Gauge& in_flight, std::pair<std::string, std::string> labels)
      : handled_(handled),
        errors_(errors),
        latency_(latency),
        in_flight_(in_flight),
        labels_(std::move(labels)) {
    in_flight_.Increment();
  }
  RpcMetricsInterceptor(const RpcMetricsInterceptor&) = delete;
  RpcMetricsInterceptor& operator=(const RpcMetricsInterceptor&) = delete;
  // A call that ended without sending a status (the client went first) counts as CANCELLED.
  ~RpcMetricsInterceptor() override {
    if (!finished_) Finish(grpc::StatusCode::CANCELLED);
  }

  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    // Counted before the status goes out, so a client that has its answer sees it counted.
    if (methods->QueryInterceptionHookPoint(InterceptionHookPoints::PRE_SEND_STATUS) &&
        !finished_) {
      Finish(methods->GetSendStatus().error_code());
    }
    methods->Proceed();
  }

 private:
  void Finish(grpc::StatusCode code) {
    finished_ = true;
    in_flight_.Decrement();
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const std::string name = absl::StatusCodeToString(static_cast<absl::StatusCode>(code));
    const prometheus::Labels labels = {
        {"service", labels_.first}, {"method", labels_.second}, {"code", name}};
    handled_.Add(labels).Increment();
    if (code != grpc::StatusCode::OK) errors_.Add(labels).Increment();
    latency_.Add(labels, RpcLatencyBuckets()).Observe(seconds);
  }

  prometheus::Family<prometheus::Counter>& handled_;
  prometheus::Family<prometheus::Counter>& errors_;
  prometheus::Family<prometheus::Histogram>& latency_;
  prometheus::Gauge& in_flight_;
  const std::pair<std::string, std::string> labels_;
  const std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  bool finished_ = false;  // hooks of one call run one at a time
};

}  // namespace

const prometheus::Histogram::BucketBoundaries& RpcLatencyBuckets() {
  static const auto* const kBuckets = new prometheus::Histogram::BucketBoundaries{
      0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5,
      1,     2.5,    5,     10,   30,    60,   120, 300,  600};
  return *kBuckets;
}

RpcMetricsFactory::RpcMetricsFactory(prometheus::Registry& registry)
    : handled_(prometheus::BuildCounter()
                   .Name("disktune_rpcs_total")
                   .Help("RPCs finished, by service, method and status code")
                   .Register(registry)),
      errors_(prometheus::BuildCounter()
                  .Name("disktune_rpc_errors_total")
                  .Help("RPCs finished with a status other than OK, by service, method and code")
                  .Register(registry)),
      latency_(prometheus::BuildHistogram()
                   .Name("disktune_rpc_duration_seconds")
                   .Help("Time from the call's start to its status, by service, method and code")
                   .Register(registry)),
      in_flight_(prometheus::BuildGauge()
                     .Name("disktune_rpcs_in_flight")
                     .Help("RPCs started and not yet finished, by service and method")
                     .Register(registry)) {}

std::pair<std::string, std::string> RpcMetricsFactory::Labels(const std::string& full_method) {
  const absl::string_view name(full_method);
  const size_t slash = name.rfind('/');
  if (name.size() > 1 && name[0] == '/' && slash != absl::string_view::npos && slash > 1 &&
      slash + 1 < name.size()) {
    // Only methods compiled into this program are labels: ours and reflection's are in
    // protobuf's generated pool; gRPC's default health service is built without it.
    std::string service(name.substr(1, slash - 1));
    std::string method(name.substr(slash + 1));
    const bool health =
        service == "grpc.health.v1.Health" && (method == "Check" || method == "Watch");
    if (health || google::protobuf::DescriptorPool::generated_pool()->FindMethodByName(
                      absl::StrCat(service, ".", method)) != nullptr) {
      return {std::move(service), std::move(method)};
    }
  }
  return {"unknown", "unknown"};
}

grpc::experimental::Interceptor* RpcMetricsFactory::CreateServerInterceptor(
    grpc::experimental::ServerRpcInfo* info) {
  std::pair<std::string, std::string> labels = Labels(info->method());
  prometheus::Gauge& in_flight =
      in_flight_.Add({{"service", labels.first}, {"method", labels.second}});
  return new RpcMetricsInterceptor(handled_, errors_, latency_, in_flight, std::move(labels));
}

}  // namespace disktune

// Issue 12: what the durable store costs. The same create (10^6 disks on the unit torus, seed 1)
// and the same Tune of it from MPS to 0.75 (deterministic: the same work every time) through the
// in-process service, with the in-memory store (range(0) = 0), SQLite with --fsync normal (1) and
// SQLite with --fsync always (2), alternating in one run. Goal: at most 10 % more time than in
// memory for either. Manual time: the call's wall time.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <numbers>
#include <string>

#include "disktune/v1/packing_service.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "server/service/durable_store.h"
#include "server/service/packing_service_impl.h"
#include "server/service/sqlite_store.h"

namespace disktune {
namespace {

double RadiusForCount(double n) { return std::sqrt(0.547 * 4 / (std::numbers::pi * n)); }

// A service with the store of `kind`, in a fresh data folder, behind an in-process channel.
class BenchServer {
 public:
  explicit BenchServer(int kind) {
    ServerOptions options;
    options.max_sessions = 4;
    std::unique_ptr<DurableStore> store = std::make_unique<VolatileStore>();
    if (kind != 0) {
      dir_ = std::filesystem::temp_directory_path() /
             ("disktune-store-bench-" + std::to_string(::getpid()));
      std::filesystem::remove_all(dir_);
      auto opened =
          SqliteStore::Open(dir_.string(), kind == 2 ? FsyncMode::kAlways : FsyncMode::kNormal);
      if (!opened.ok()) {
        error_ = std::string(opened.status().message());
        return;
      }
      store = *std::move(opened);
    }
    service_ =
        std::make_unique<PackingServiceImpl>(options, /*authenticator=*/nullptr, std::move(store));
    grpc::ServerBuilder builder;
    builder.SetMaxReceiveMessageSize(options.max_message_bytes);
    builder.SetMaxSendMessageSize(options.max_message_bytes);
    builder.RegisterService(service_.get());
    server_ = builder.BuildAndStart();
    stub_ = v1::PackingService::NewStub(server_->InProcessChannel({}));
  }
  ~BenchServer() {
    if (server_ != nullptr) server_->Shutdown();
    server_.reset();
    service_.reset();
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }
  const std::string& error() const { return error_; }
  v1::PackingService::Stub& stub() { return *stub_; }

 private:
  std::filesystem::path dir_;
  std::string error_;
  std::unique_ptr<PackingServiceImpl> service_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<v1::PackingService::Stub> stub_;
};

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// range(0): store kind; range(1): disks. Each iteration: a create, then a Tune to 0.75, each
// timed; the benchmark's time is the Tune's, the create's is the counter create_s.
void BM_CreateAndTune(benchmark::State& state) {
  BenchServer server(static_cast<int>(state.range(0)));
  if (!server.error().empty()) {
    state.SkipWithError(server.error().c_str());
    return;
  }
  double create_seconds = 0, disks = 0, density = 0, changes = 0;
  int64_t revisions = 0;
  for (auto _ : state) {
    v1::CreateSessionRequest create;
    create.set_session_id("bench");
    v1::Session* session = create.mutable_session();
    session->mutable_domain()->mutable_periodic_square()->set_side(1.0);
    session->mutable_sizing()->mutable_uniform()->set_radius(
        RadiusForCount(static_cast<double>(state.range(1))));
    session->set_seed(1);
    v1::Session created;
    auto start = std::chrono::steady_clock::now();
    {
      grpc::ClientContext context;
      const grpc::Status status = server.stub().CreateSession(&context, create, &created);
      if (!status.ok()) {
        state.SkipWithError(("CreateSession failed: " + status.error_message()).c_str());
        return;
      }
    }
    create_seconds += Seconds(start);
    disks = static_cast<double>(created.stats().disk_count());
    start = std::chrono::steady_clock::now();
    {
      grpc::ClientContext context;
      v1::TuneRequest tune;
      tune.set_name(created.name());
      tune.set_target_density(0.75);
      auto progress = server.stub().Tune(&context, tune);
      v1::TuneProgress message;
      while (progress->Read(&message)) {
        if (message.done()) {
          density = message.stats().density();
          revisions = message.revision();
          changes = static_cast<double>(message.injected() + message.ejected() + message.moved());
        }
      }
      const grpc::Status status = progress->Finish();
      if (!status.ok()) {
        state.SkipWithError(("Tune failed: " + status.error_message()).c_str());
        return;
      }
    }
    const double tune_seconds = Seconds(start);
    state.SetIterationTime(tune_seconds);
    grpc::ClientContext context;
    v1::DeleteSessionRequest erase;
    erase.set_name(created.name());
    google::protobuf::Empty empty;
    (void)server.stub().DeleteSession(&context, erase, &empty);
  }
  state.counters["disks"] = disks;
  state.counters["density"] = density;
  state.counters["revisions"] = static_cast<double>(revisions);
  state.counters["create_s"] = create_seconds / static_cast<double>(state.iterations());
  state.counters["changes_per_s"] = benchmark::Counter(changes, benchmark::Counter::kIsRate);
}
// Memory, SQLite normal, memory, SQLite normal, SQLite always: alternating, so that a change in
// the machine's load shows in both.
BENCHMARK(BM_CreateAndTune)
    ->Args({0, 1'000'000})
    ->Args({1, 1'000'000})
    ->Args({0, 1'000'000})
    ->Args({1, 1'000'000})
    ->Args({2, 1'000'000})
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kSecond);

}  // namespace
}  // namespace disktune

BENCHMARK_MAIN();

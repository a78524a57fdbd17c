// Issue 9: readers must not slow a Tune much (8 concurrent GetStats readers at most 1.5 times).
// The real PackingServiceImpl runs in-process behind a grpc::Server on 127.0.0.1, port 0. Each
// iteration creates the same session afresh and tunes it to the target density while range(1)
// reader threads call GetStats (or, for range(2) = 1, StreamPoints) back to back until the Tune
// ends; readers = 0 is the baseline of the same run. Tune time is wall time (manual time).
#include <benchmark/benchmark.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include "disktune/v1/packing_service.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "tests/bench/loopback_server.h"

namespace disktune {
namespace {

// The radius whose MPS of the unit torus holds about n disks (density 0.547).
double RadiusForCount(double n) { return std::sqrt(0.547 * 4 / (std::numbers::pi * n)); }

// One server for every case of the run.
LoopbackServer& TheServer() {
  static LoopbackServer* const server = new LoopbackServer;
  return *server;
}

// range(0): disks; range(1): readers; range(2): 0 GetStats, 1 StreamPoints.
void BM_TuneWithReaders(benchmark::State& state) {
  LoopbackServer& server = TheServer();
  if (!server.ok()) {
    state.SkipWithError("could not start the server on 127.0.0.1:0");
    return;
  }
  const auto stub = v1::PackingService::NewStub(server.channel());
  const int readers = static_cast<int>(state.range(1));
  const bool stream = state.range(2) != 0;
  int64_t reads = 0, read_errors = 0, disks = 0, stale_reads = 0;
  double read_seconds = 0, final_density = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const std::string id = "tune-readers";
    {
      grpc::ClientContext context;
      v1::DeleteSessionRequest request;
      request.set_name("sessions/" + id);
      google::protobuf::Empty empty;
      (void)stub->DeleteSession(&context, request, &empty);
    }
    v1::CreateSessionRequest create;
    create.set_session_id(id);
    v1::Session* session = create.mutable_session();
    session->mutable_domain()->mutable_periodic_square()->set_side(1.0);
    session->mutable_sizing()->mutable_uniform()->set_radius(
        RadiusForCount(static_cast<double>(state.range(0))));
    session->set_seed(1);
    v1::Session created;
    {
      grpc::ClientContext context;
      context.set_deadline(std::chrono::system_clock::now() + std::chrono::minutes(5));
      const grpc::Status status = stub->CreateSession(&context, create, &created);
      if (!status.ok()) {
        state.SkipWithError(("CreateSession failed: " + status.error_message()).c_str());
        return;
      }
    }
    disks = created.stats().disk_count();
    state.ResumeTiming();

    std::atomic<bool> tuning{true};
    std::atomic<int64_t> reads_now{0}, errors_now{0}, stale_now{0};
    std::atomic<int64_t> newest_revision{1};
    std::atomic<double> read_time{0};
    const auto start = std::chrono::steady_clock::now();
    {
      std::vector<std::jthread> threads;
      for (int k = 0; k < readers; ++k) {
        threads.emplace_back([&] {
          const auto reader_stub = v1::PackingService::NewStub(server.channel());
          while (tuning.load()) {
            grpc::ClientContext context;
            context.set_deadline(std::chrono::system_clock::now() + std::chrono::minutes(2));
            const auto t0 = std::chrono::steady_clock::now();
            grpc::Status status;
            int64_t revision = 0;
            const int64_t newest_before = newest_revision.load();
            if (stream) {
              v1::StreamPointsRequest request;
              request.set_name(created.name());
              auto reader = reader_stub->StreamPoints(&context, request);
              v1::PointsChunk chunk;
              while (reader->Read(&chunk)) revision = chunk.revision();
              status = reader->Finish();
            } else {
              v1::GetStatsRequest request;
              request.set_name(created.name());
              v1::PackingStats stats;
              status = reader_stub->GetStats(&context, request, &stats);
              revision = stats.revision();
              if (status.ok() && (!stats.conflict_free() || !stats.maximal())) ++errors_now;
            }
            if (!status.ok()) {
              if (tuning.load()) ++errors_now;
              continue;
            }
            if (revision < newest_before) ++stale_now;
            ++reads_now;
            double expected = read_time.load();
            const double dt =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            while (!read_time.compare_exchange_weak(expected, expected + dt)) {
            }
          }
        });
      }
      grpc::ClientContext context;
      context.set_deadline(std::chrono::system_clock::now() + std::chrono::minutes(10));
      v1::TuneRequest tune;
      tune.set_name(created.name());
      tune.set_target_density(0.75);
      auto progress = stub->Tune(&context, tune);
      v1::TuneProgress message;
      while (progress->Read(&message)) {
        newest_revision = message.revision();
        if (message.done()) final_density = message.stats().density();
      }
      const grpc::Status status = progress->Finish();
      tuning = false;
      if (!status.ok()) {
        state.SkipWithError(("Tune failed: " + status.error_message()).c_str());
        return;
      }
    }
    const double tune_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    state.SetIterationTime(tune_seconds);
    reads += reads_now;
    read_errors += errors_now;
    stale_reads += stale_now;
    read_seconds += read_time;
  }
  state.counters["disks"] = static_cast<double>(disks);
  state.counters["density"] = final_density;
  state.counters["reads"] = static_cast<double>(reads) / state.iterations();
  state.counters["read_errors"] = static_cast<double>(read_errors);
  state.counters["stale_reads"] = static_cast<double>(stale_reads);
  state.counters["mean_read_s"] = reads > 0 ? read_seconds / static_cast<double>(reads) : 0;
}
// Baseline (0 readers) then 8 GetStats readers, then 8 StreamPoints readers, at 10^5 and 10^6.
BENCHMARK(BM_TuneWithReaders)
    ->ArgsProduct({{100'000, 1'000'000}, {0, 8}, {0}})
    ->Args({1'000'000, 8, 1})
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kSecond);

}  // namespace
}  // namespace disktune

BENCHMARK_MAIN();

// StreamPoints over loopback TCP (guide section 6: 1 M points to a client in under 0.5 s; under
// 64 bytes of session memory a disk). The real PackingServiceImpl runs in-process behind a
// grpc::Server on 127.0.0.1, port 0; one session of about 10^6 disks is created once through
// the RPC, then each iteration streams all of it over a real TCP channel.
#include <benchmark/benchmark.h>
#include <malloc.h>
#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "disktune/v1/packing_service.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "tests/bench/loopback_server.h"

namespace disktune {
namespace {

constexpr int64_t kTargetDisks = 1'000'000;

// The radius whose MPS of the unit torus holds about n disks (density 0.547).
double RadiusForCount(double n) { return std::sqrt(0.547 * 4 / (std::numbers::pi * n)); }

// Resident set size of this process in bytes (0 if /proc is unreadable). smaps_rollup walks the
// page tables, so unlike VmRSS in /proc/self/status (per-thread counters folded in lazily) it
// is exact right after another thread frees or trims memory.
double ResidentBytes() {
  std::ifstream rollup("/proc/self/smaps_rollup");
  std::string line;
  while (std::getline(rollup, line)) {
    long kib = 0;
    if (std::sscanf(line.c_str(), "Rss: %ld kB", &kib) == 1) return 1024.0 * kib;
  }
  return 0;
}

// CPU seconds used by every thread of this process (server and client alike).
double ProcessCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// The server, one session and a client channel, set up once for every repetition.
struct StreamSetup {
  std::unique_ptr<LoopbackServer> server;
  std::unique_ptr<v1::PackingService::Stub> stub;
  std::string session_name;
  int64_t disk_count = 0;
  double rss_bytes_per_disk = 0;          // RSS growth across CreateSession
  double rss_trimmed_bytes_per_disk = 0;  // the same after malloc_trim(0)
  double rss_baseline = 0;                // before CreateSession, trimmed
  double trim_seconds = 0;                // what that malloc_trim(0) cost
  double create_seconds = 0;
};

// Empty string on success, else what went wrong.
std::string SetUp(StreamSetup* setup) {
  setup->server = std::make_unique<LoopbackServer>();
  if (!setup->server->ok()) return "could not start the server on 127.0.0.1:0";
  setup->stub = v1::PackingService::NewStub(setup->server->channel());

  v1::CreateSessionRequest request;
  request.set_session_id("stream-bench");
  v1::Session* session = request.mutable_session();
  session->mutable_domain()->mutable_periodic_square()->set_side(1.0);
  session->mutable_sizing()->mutable_uniform()->set_radius(
      RadiusForCount(static_cast<double>(kTargetDisks)));
  session->set_seed(1);

  // Trim first so the baseline holds no freed-but-retained memory either.
  malloc_trim(0);
  const double rss_before = ResidentBytes();
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::minutes(5));
  v1::Session created;
  const auto start = std::chrono::steady_clock::now();
  const grpc::Status status = setup->stub->CreateSession(&context, request, &created);
  setup->create_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!status.ok()) return "CreateSession failed: " + status.error_message();
  if (!created.stats().conflict_free() || !created.stats().maximal()) {
    return "the created session is not conflict-free and maximal";
  }
  const double rss_after = ResidentBytes();
  const auto trim_start = std::chrono::steady_clock::now();
  malloc_trim(0);
  setup->trim_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - trim_start).count();
  const double rss_trimmed = ResidentBytes();
  setup->rss_baseline = rss_before;
  setup->session_name = created.name();
  setup->disk_count = created.stats().disk_count();
  const double n = static_cast<double>(setup->disk_count);
  setup->rss_bytes_per_disk = (rss_after - rss_before) / n;
  setup->rss_trimmed_bytes_per_disk = (rss_trimmed - rss_before) / n;
  return "";
}

// Streams every disk of the session into one vector (reserved once) per iteration and checks
// that the chunks tile [0, total) in order.
void BM_StreamPointsLoopback(benchmark::State& state, const StreamSetup* setup) {
  std::vector<double> xyr;
  xyr.reserve(static_cast<size_t>(setup->disk_count) * 3);
  v1::StreamPointsRequest request;
  request.set_name(setup->session_name);
  v1::PointsChunk chunk;
  int64_t points = 0;
  int64_t chunks = 0;
  // On a shared machine wall time swings with other load; the CPU the server and client spend
  // per stream does not, and bounds the wall time on an idle machine.
  const double cpu_start = ProcessCpuSeconds();
  for (auto _ : state) {
    xyr.clear();
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
    const std::unique_ptr<grpc::ClientReader<v1::PointsChunk>> reader =
        setup->stub->StreamPoints(&context, request);
    while (reader->Read(&chunk)) {
      if (chunk.offset() * 3 != static_cast<int64_t>(xyr.size()) ||
          chunk.total() != setup->disk_count) {
        state.SkipWithError("a chunk is out of order or reports the wrong total");
        return;
      }
      xyr.insert(xyr.end(), chunk.xyr().begin(), chunk.xyr().end());
      ++chunks;
    }
    const grpc::Status status = reader->Finish();
    if (!status.ok()) {
      state.SkipWithError(("StreamPoints failed: " + status.error_message()).c_str());
      return;
    }
    if (static_cast<int64_t>(xyr.size()) != 3 * setup->disk_count) {
      state.SkipWithError("the stream did not deliver every disk");
      return;
    }
    points += setup->disk_count;
    benchmark::DoNotOptimize(xyr.data());
  }
  const double cpu_seconds = ProcessCpuSeconds() - cpu_start;
  // What the streams left resident (server snapshots freed but possibly kept by malloc), with
  // the client's own copy released first.
  xyr = {};
  chunk.Clear();
  const double n = static_cast<double>(setup->disk_count);
  state.counters["rss_after_streams_B_per_disk"] = (ResidentBytes() - setup->rss_baseline) / n;
  malloc_trim(0);
  state.counters["rss_after_streams_trimmed_B_per_disk"] =
      (ResidentBytes() - setup->rss_baseline) / n;
  const double iterations = static_cast<double>(state.iterations());
  state.counters["process_cpu_ms"] = 1e3 * cpu_seconds / iterations;
  state.counters["points"] = static_cast<double>(setup->disk_count);
  state.counters["chunks"] = static_cast<double>(chunks) / iterations;
  state.counters["points_per_s"] =
      benchmark::Counter(static_cast<double>(points), benchmark::Counter::kIsRate);
  state.counters["MiB_per_s"] = benchmark::Counter(
      static_cast<double>(points) * 3 * sizeof(double) / (1 << 20), benchmark::Counter::kIsRate);
  state.counters["rss_B_per_disk"] = setup->rss_bytes_per_disk;
  state.counters["rss_trimmed_B_per_disk"] = setup->rss_trimmed_bytes_per_disk;
  state.counters["create_s"] = setup->create_seconds;
  state.counters["trim_ms"] = 1e3 * setup->trim_seconds;
}

}  // namespace
}  // namespace disktune

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  disktune::StreamSetup setup;
  if (const std::string error = disktune::SetUp(&setup); !error.empty()) {
    std::fprintf(stderr, "stream_bench: %s\n", error.c_str());
    return 1;
  }
  benchmark::RegisterBenchmark("BM_StreamPointsLoopback", disktune::BM_StreamPointsLoopback, &setup)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  setup.server.reset();
  return 0;
}

// The server's memory budget (--max-memory-bytes) and the creates in flight that count against
// --max-sessions: refusals come before the work (promptly, and before the memory is allocated),
// reservations are released when calls end and sessions go, and the process's RSS stays within
// the budget.
#include "server/service/memory_budget.h"

#include <atomic>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "server/service/server_options.h"
#include "tests/service/process_memory.h"
#include "tests/service/test_server.h"

namespace disktune {
namespace {

using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

constexpr int64_t k64MiB = int64_t{64} << 20;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// About n disks on the unit torus.
v1::CreateSessionRequest TorusOf(double disks, const std::string& id = "", uint64_t seed = 7) {
  return TorusRequest(1, std::sqrt(0.547 * 4 / M_PI / disks), id, seed);
}

TEST(MemoryBudgetTest, ReservesReleasesAndRefusesWithTheFigures) {
  MemoryBudget budget(1000);
  {
    absl::StatusOr<MemoryBudget::Reservation> a = budget.Reserve(600, "a");
    ASSERT_TRUE(a.ok());
    EXPECT_EQ(budget.in_use(), 600);
    absl::StatusOr<MemoryBudget::Reservation> b = budget.Reserve(500, "a GetMesh of sessions/x");
    ASSERT_EQ(b.status().code(), absl::StatusCode::kResourceExhausted);
    EXPECT_THAT(b.status().message(),
                HasSubstr("a GetMesh of sessions/x needs an estimated 500 B"));
    EXPECT_THAT(b.status().message(), HasSubstr("budget is 1 kB (--max-memory-bytes 1000)"));
    EXPECT_THAT(b.status().message(), HasSubstr("600 B of it is in use"));
    EXPECT_THAT(b.status().message(), HasSubstr("retry when other calls have finished"));
    a->Resize(100);  // the actual size once known, below the estimate
    EXPECT_EQ(budget.in_use(), 100);
    MemoryBudget::Reservation moved = *std::move(a);
    EXPECT_EQ(budget.in_use(), 100);
    absl::StatusOr<MemoryBudget::Reservation> c = budget.Reserve(900, "c");
    ASSERT_TRUE(c.ok());
    EXPECT_EQ(budget.in_use(), 1000);
  }
  EXPECT_EQ(budget.in_use(), 0);
  const absl::Status never = budget.Reserve(2000, "x").status();
  EXPECT_THAT(never.message(), HasSubstr("more than the whole budget"));
  EXPECT_EQ(budget.Reserve(std::nan(""), "nan").status().code(),
            absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(budget.Reserve(1e30, "huge").status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(budget.in_use(), 0);
}

TEST(MemoryBudgetTest, ATenantStaysWithinItsShare) {
  MemoryBudget budget(1000);
  const Tenant alice{"alice", {.memory_share = 0.3}};
  const Tenant bob{"bob", {}};
  absl::StatusOr<MemoryBudget::Reservation> a = budget.Reserve(200, "a", &alice);
  ASSERT_TRUE(a.ok());
  const absl::Status over = budget.Reserve(200, "a GetMesh of sessions/x", &alice).status();
  EXPECT_EQ(over.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(over.message(), HasSubstr("tenant alice may use 300 B"));
  EXPECT_THAT(over.message(), HasSubstr("memory_share 0.3"));
  EXPECT_THAT(over.message(), HasSubstr("200 B of it is in use"));
  EXPECT_THAT(budget.Reserve(400, "x", &alice).status().message(),
              HasSubstr("more than the whole share"));
  // bob's share is the whole budget: what alice does not use.
  absl::StatusOr<MemoryBudget::Reservation> b = budget.Reserve(800, "b", &bob);
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(budget.tenant_in_use("alice"), 200);
  EXPECT_EQ(budget.tenant_in_use("bob"), 800);
  a->Resize(100);  // a session's actual size
  EXPECT_EQ(budget.tenant_in_use("alice"), 100);
  MemoryBudget::Reservation moved = *std::move(a);
  moved.Release();
  EXPECT_EQ(budget.tenant_in_use("alice"), 0);
  EXPECT_EQ(budget.in_use(), 800);
  EXPECT_TRUE(budget.Reserve(200, "a", &alice).ok());
}

TEST(MemoryBudgetTest, DefaultComesFromTheCgroupOrPhysicalMemory) {
  EXPECT_EQ(ParseCgroupMemoryLimit("max\n"), 0);
  EXPECT_EQ(ParseCgroupMemoryLimit("9223372036854771712\n"), 0);  // v1's "unlimited"
  EXPECT_EQ(ParseCgroupMemoryLimit("8589934592\n"), int64_t{8} << 30);
  EXPECT_EQ(ParseCgroupMemoryLimit("lots"), -1);
  const int64_t machine = MachineMemoryLimitBytes();
  EXPECT_GT(machine, 0);
  EXPECT_NEAR(static_cast<double>(DefaultMaxMemoryBytes()),
              kDefaultMemoryFraction * static_cast<double>(machine), 4096);
  EXPECT_EQ(ServerOptions().max_memory_bytes, DefaultMaxMemoryBytes());

  ServerOptions options;
  options.max_memory_bytes = 1 << 20;
  const absl::Status status = options.Validate();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), HasSubstr("max_memory_bytes must be >= 16777216"));
  options.max_memory_bytes = k64MiB;
  EXPECT_TRUE(options.Validate().ok());
}

// Issue 9: with two free slots, six concurrent 10^6-disk creates all ran for 35 s and four were
// then refused. Now the creates in flight hold their slots: two run, four are refused at once.
TEST(MemoryBudgetTest, CreatesInFlightCountAgainstMaxSessions) {
  ServerOptions options = TestServer::DefaultOptions();
  options.max_sessions = 3;
  TestServer server(options);
  v1::Session held;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.05, "held"), &held).ok());

  constexpr int kCreates = 6;
  std::vector<grpc::Status> statuses(kCreates);
  std::vector<double> seconds(kCreates);
  std::atomic<int> ready{0};
  {
    std::vector<std::thread> threads;
    for (int i = 0; i < kCreates; ++i) {
      threads.emplace_back([&, i] {
        ++ready;
        while (ready.load() < kCreates) std::this_thread::yield();
        v1::Session session;
        const auto start = Clock::now();
        statuses[i] = server.Create(TorusOf(3e5, "", 100 + i), &session);
        seconds[i] = SecondsSince(start);
      });
    }
    for (std::thread& t : threads) t.join();
  }
  int ok = 0, refused = 0;
  double fastest_ok = 1e9, slowest_refusal = 0;
  for (int i = 0; i < kCreates; ++i) {
    if (statuses[i].ok()) {
      ++ok;
      fastest_ok = std::min(fastest_ok, seconds[i]);
    } else {
      EXPECT_STATUS(statuses[i], grpc::StatusCode::RESOURCE_EXHAUSTED, "and is creating");
      ++refused;
      slowest_refusal = std::max(slowest_refusal, seconds[i]);
    }
  }
  EXPECT_EQ(ok, 2);
  EXPECT_EQ(refused, 4);
  // Refused before the work: in well under the time of one create (about 1 s here).
  EXPECT_LT(slowest_refusal, 0.25 * fastest_ok) << "fastest create " << fastest_ok << " s";
  EXPECT_EQ(server.service().session_count(), 3);

  // A refused or finished create gives its slot back: after a delete, one more fits.
  v1::Session session;
  EXPECT_STATUS(server.Create(TorusRequest(1, 0.05), &session),
                grpc::StatusCode::RESOURCE_EXHAUSTED, "its maximum being 3");
  ASSERT_TRUE(server.Delete(held.name()).ok());
  EXPECT_TRUE(server.Create(TorusRequest(1, 0.05), &session).ok());
}

TEST(MemoryBudgetTest, ConcurrentCreatesOfOneIdAreRefusedAtOnce) {
  TestServer server;
  std::atomic<bool> started{false};
  grpc::Status first;
  std::thread slow([&] {
    v1::Session session;
    started = true;
    first = server.Create(TorusOf(3e5, "same"), &session);
  });
  while (!started.load()) std::this_thread::yield();
  // Wait until the first create is in flight (it takes about a second).
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  v1::Session session;
  const auto start = Clock::now();
  const grpc::Status second = server.Create(TorusRequest(1, 0.05, "same"), &session);
  const double refused_after = SecondsSince(start);
  slow.join();
  ASSERT_TRUE(first.ok()) << first.error_message();
  EXPECT_STATUS(second, grpc::StatusCode::ALREADY_EXISTS, "is being created by another call");
  EXPECT_LT(refused_after, 0.2);
}

// Issue 9's acceptance at a small scale: a create whose estimate is over the budget is refused
// before it allocates, with the figures in the message.
TEST(MemoryBudgetTest, CreateOverTheBudgetIsRefusedBeforeAllocating) {
  ServerOptions options = TestServer::DefaultOptions();
  options.max_memory_bytes = k64MiB;
  options.max_disks_per_session = 2'000'000;
  TestServer server(options);
  v1::Session session;
  grpc::Status status;
  const auto start = Clock::now();
  const int64_t growth = PeakRssGrowth([&] { status = server.Create(TorusOf(1e6), &session); });
  const double seconds = SecondsSince(start);
  EXPECT_STATUS(status, grpc::StatusCode::RESOURCE_EXHAUSTED,
                "a create of about 1000000 disks needs an estimated");
  EXPECT_THAT(status.error_message(), HasSubstr("(--max-memory-bytes 67108864)"));
  EXPECT_THAT(status.error_message(), HasSubstr("0 B of it is in use"));
  EXPECT_THAT(status.error_message(), HasSubstr("more than the whole budget"));
  EXPECT_LT(seconds, 0.2);
  if (growth >= 0) {
    EXPECT_LT(growth, 8 << 20) << "the refused create allocated";
  }
  EXPECT_EQ(server.service().memory_in_use(), 0);
  EXPECT_EQ(server.service().session_count(), 0);
}

grpc::Status Mesh(TestServer& server, const std::string& name) {
  grpc::ClientContext context;
  v1::GetMeshRequest request;
  request.set_name(name);
  auto reader = server.stub().GetMesh(&context, request);
  v1::MeshChunk chunk;
  while (reader->Read(&chunk)) {
  }
  return reader->Finish();
}

grpc::Status Analyze(TestServer& server, const std::string& name) {
  grpc::ClientContext context;
  v1::AnalyzeRequest request;
  request.set_name(name);
  request.set_max_frequency(32);
  v1::Analysis analysis;
  return server.stub().Analyze(&context, request, &analysis);
}

TEST(MemoryBudgetTest, MeshAnalyzeTuneAndPointsAreRefusedWhenTheBudgetIsTaken) {
  ServerOptions options = TestServer::DefaultOptions();
  options.max_memory_bytes = k64MiB;
  TestServer server(options);
  v1::Session session;
  ASSERT_TRUE(server.Create(TorusOf(5e4, "s"), &session).ok());
  // The session holds its share: about 50 bytes a disk.
  const int64_t held = server.service().memory_in_use();
  EXPECT_GT(held, 5e4 * 36);
  EXPECT_LT(held, 5e4 * 80);

  // Something beside the service takes all but 1 MiB of the budget.
  absl::StatusOr<MemoryBudget::Reservation> other =
      server.mutable_service().memory_budget().Reserve(
          static_cast<double>(k64MiB - held - (1 << 20)), "the test");
  ASSERT_TRUE(other.ok());
  grpc::Status mesh, analyze, tune, points;
  const int64_t growth = PeakRssGrowth([&] {
    mesh = Mesh(server, session.name());
    analyze = Analyze(server, session.name());
    std::vector<v1::TuneProgress> messages;
    tune = server.Tune(TuneRequestFor(session.name(), 0.7), &messages);
    std::vector<v1::PointsChunk> chunks;
    points = server.Points(session.name(), &chunks);
  });
  EXPECT_STATUS(mesh, grpc::StatusCode::RESOURCE_EXHAUSTED, "a GetMesh of sessions/s needs");
  EXPECT_STATUS(analyze, grpc::StatusCode::RESOURCE_EXHAUSTED, "an Analyze of sessions/s needs");
  EXPECT_STATUS(tune, grpc::StatusCode::RESOURCE_EXHAUSTED, "a Tune of sessions/s needs");
  EXPECT_STATUS(points, grpc::StatusCode::RESOURCE_EXHAUSTED, "a StreamPoints of sessions/s needs");
  EXPECT_THAT(mesh.error_message(), HasSubstr("of it is in use"));
  EXPECT_THAT(mesh.error_message(), HasSubstr("retry when other calls have finished"));
  if (growth >= 0) {
    EXPECT_LT(growth, 4 << 20) << "refused calls allocated";
  }

  // Given the budget back, the same calls run, and release what they reserved when they end.
  other->Release();
  EXPECT_TRUE(Mesh(server, session.name()).ok());
  EXPECT_TRUE(Analyze(server, session.name()).ok());
  std::vector<v1::PointsChunk> chunks;
  EXPECT_TRUE(server.Points(session.name(), &chunks).ok());
  EXPECT_EQ(server.service().memory_in_use(), held);
  std::vector<v1::TuneProgress> messages;
  ASSERT_TRUE(server.Tune(TuneRequestFor(session.name(), 0.7), &messages).ok());
  // The tuned session holds more disks, and its share follows them.
  EXPECT_GT(server.service().memory_in_use(), held);
  ASSERT_TRUE(server.Delete(session.name()).ok());
  EXPECT_EQ(server.service().memory_in_use(), 0);
}

// Six clients each create, mesh, analyze and delete a session under a 64 MiB budget, retrying
// what is refused: every call that runs fits beside the others, and the process's peak RSS stays
// within the memory limit the budget is the kDefaultMemoryFraction share of. What the budget does
// not count (allocator arenas keeping freed pages, gRPC buffers, the clients, which run in this
// process too) is the rest: run alone this grew by 50 to 61 MB, once 81 MB in the whole suite.
TEST(MemoryBudgetTest, RssStaysUnderTheBudget) {
  ServerOptions options = TestServer::DefaultOptions();
  options.max_memory_bytes = k64MiB;
  TestServer server(options);
  constexpr int kClients = 6;
  std::atomic<int> refusals{0};
  std::vector<grpc::Status> statuses(kClients);
  // Runs `call` until it is not RESOURCE_EXHAUSTED (or 120 s have passed: on a loaded 2-core
  // machine six clients' creates, meshes and analyses queue for minutes; 20 s was seen to fail).
  const auto retried = [&](const auto& call) {
    const auto give_up = Clock::now() + std::chrono::seconds(120);
    grpc::Status status = call();
    while (status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED && Clock::now() < give_up) {
      ++refusals;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      status = call();
    }
    return status;
  };
  const int64_t growth = PeakRssGrowth([&] {
    std::vector<std::thread> threads;
    for (int i = 0; i < kClients; ++i) {
      threads.emplace_back([&, i] {
        v1::Session session;
        grpc::Status& status = statuses[i];
        status = retried([&] { return server.Create(TorusOf(1e5, "", 10 + i), &session); });
        if (status.ok()) status = retried([&] { return Mesh(server, session.name()); });
        if (status.ok()) status = retried([&] { return Analyze(server, session.name()); });
        if (status.ok()) status = server.Delete(session.name());
      });
    }
    for (std::thread& t : threads) t.join();
  });
  for (const grpc::Status& s : statuses) EXPECT_TRUE(s.ok()) << s.error_message();
  // The budget does not fit every client's calls at once: some had to wait.
  EXPECT_GT(refusals.load(), 0);
  EXPECT_EQ(server.service().memory_in_use(), 0);
  if (growth < 0) GTEST_SKIP() << "/proc/self/clear_refs is not writable here";
  EXPECT_LT(static_cast<double>(growth), static_cast<double>(k64MiB) / kDefaultMemoryFraction);
  std::printf("64 MiB budget: %d clients done after %d refusals; peak RSS grew by %.1f MB\n",
              kClients, refusals.load(), static_cast<double>(growth) / 1e6);
}

}  // namespace
}  // namespace disktune

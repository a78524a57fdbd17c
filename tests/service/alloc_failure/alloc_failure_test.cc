// Allocation failures inside calls (issue 10): a test hook in this binary's replacement of the
// global operator new makes every allocation of at least `fail_from` bytes throw std::bad_alloc,
// on any thread, while a test asks for it. The server must answer each such call with
// RESOURCE_EXHAUSTED and a message, go on serving, and keep every session valid. Its own binary:
// the replacement would reach every other test.
#include <atomic>
#include <cstdlib>
#include <limits>
#include <new>
#include <vector>

#include "tests/service/test_server.h"

namespace {

// A hook of this test binary only (the server has no such global).
std::atomic<size_t> fail_from{std::numeric_limits<size_t>::max()};
std::atomic<int64_t> failed{0};

}  // namespace

void* operator new(size_t n) {
  if (n >= fail_from.load(std::memory_order_relaxed)) {
    failed.fetch_add(1, std::memory_order_relaxed);
    throw std::bad_alloc();
  }
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }
void operator delete[](void* p, size_t) noexcept { std::free(p); }

namespace disktune {
namespace {

// Allocations of `bytes` or more fail while this lives.
class FailLargeAllocations {
 public:
  explicit FailLargeAllocations(size_t bytes) { fail_from = bytes; }
  ~FailLargeAllocations() { fail_from = std::numeric_limits<size_t>::max(); }
};

void ExpectValidSession(TestServer& server, const std::string& name) {
  v1::PackingStats stats;
  const grpc::Status status = server.Stats(name, &stats);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_TRUE(stats.conflict_free()) << name;
  EXPECT_TRUE(stats.maximal()) << name;
}

TEST(AllocationFailureTest, CallsThatCannotAllocateFailCleanlyAndTheServerGoesOn) {
  ServerOptions options = TestServer::DefaultOptions();
  options.max_disks_per_session = 2'000'000;
  TestServer server(options);
  v1::Session held;
  // About 2 x 10^5 disks, 540 r across: tuned in tiles on worker threads.
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.00185, "held"), &held).ok());

  // A create whose packing vectors (16 bytes a disk) cannot be had.
  {
    const FailLargeAllocations fail(4 << 20);
    v1::Session big;
    EXPECT_STATUS(server.Create(TorusRequest(1, 0.0008, "big"), &big),
                  grpc::StatusCode::RESOURCE_EXHAUSTED, "out of memory");
  }
  // StreamPoints' snapshot (24 bytes a disk: 4.8 MB) and GetStats' snapshot for verification.
  {
    const FailLargeAllocations fail(1 << 20);
    std::vector<v1::PointsChunk> chunks;
    const grpc::Status points = server.Points(held.name(), &chunks);
    EXPECT_EQ(points.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << points.error_message();
  }
  // A Tune whose buffers or tile copies cannot be had, wherever that happens.
  {
    const FailLargeAllocations fail(1 << 20);
    std::vector<v1::TuneProgress> messages;
    const grpc::Status tuned = server.Tune(TuneRequestFor(held.name(), 0.7), &messages);
    EXPECT_EQ(tuned.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << tuned.error_message();
  }
  EXPECT_GT(failed.load(), 0);

  // Alive: every call works again, the held session is valid and still tunes.
  ExpectValidSession(server, held.name());
  std::vector<v1::TuneProgress> messages;
  const grpc::Status tuned = server.Tune(TuneRequestFor(held.name(), 0.6), &messages);
  ASSERT_TRUE(tuned.ok()) << tuned.error_message();
  ExpectValidSession(server, held.name());
  v1::Session small;
  EXPECT_TRUE(server.Create(TorusRequest(1, 0.02, "small"), &small).ok());
}

}  // namespace
}  // namespace disktune

// The Tune RPC behind a real grpc::Server (in-process channel): targets reached with verified
// final states, progress messages, exact codes for bad requests (and the session untouched),
// one Tune per session, consistent reads while tuning, cancellation, deadlines, shutdown and
// determinism.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "google/protobuf/util/message_differencer.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "tests/service/test_server.h"

namespace disktune {
namespace {

using ::google::protobuf::util::MessageDifferencer;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// One disk's density on the unit torus: pi r^2 / 4.
double OneDisk(double r) { return M_PI * r * r / 4; }

void ExpectValid(const v1::PackingStats& stats) {
  EXPECT_TRUE(stats.conflict_free());
  EXPECT_TRUE(stats.maximal());
  EXPECT_EQ(stats.conflict_count(), 0);
  EXPECT_GE(stats.min_distance_ratio(), 1 - 1e-9);
  EXPECT_LE(stats.max_gap_ratio(), 1 + 1e-9);
}

// The smallest periodic distance between the centres of uniform disks of radius r on the unit
// torus, by a grid of cells of side >= r (infinity when no pair is closer than r).
double MinDistanceOnUnitTorus(const std::vector<double>& xyr, double r) {
  const int cells = static_cast<int>(1 / r);
  std::vector<std::vector<int>> grid(static_cast<size_t>(cells) * cells);
  const auto cell = [&](double v) { return std::min(cells - 1, static_cast<int>(v * cells)); };
  const size_t n = xyr.size() / 3;
  for (size_t i = 0; i < n; ++i) {
    grid[static_cast<size_t>(cell(xyr[3 * i]) * cells + cell(xyr[3 * i + 1]))].push_back(
        static_cast<int>(i));
  }
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < n; ++i) {
    const int cx = cell(xyr[3 * i]), cy = cell(xyr[3 * i + 1]);
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        const int gx = (cx + dx + cells) % cells, gy = (cy + dy + cells) % cells;
        for (const int j : grid[static_cast<size_t>(gx * cells + gy)]) {
          if (static_cast<size_t>(j) == i) continue;
          double ddx = std::abs(xyr[3 * i] - xyr[3 * j]);
          double ddy = std::abs(xyr[3 * i + 1] - xyr[3 * j + 1]);
          ddx = std::min(ddx, 1 - ddx);
          ddy = std::min(ddy, 1 - ddy);
          best = std::min(best, std::hypot(ddx, ddy));
        }
      }
    }
  }
  return best;
}

// A Tune running on its own thread, for tests that act while it runs.
class BackgroundTune {
 public:
  BackgroundTune(v1::PackingService::Stub& stub, const v1::TuneRequest& request,
                 std::chrono::milliseconds timeout = std::chrono::seconds(300)) {
    context_.set_deadline(std::chrono::system_clock::now() + timeout);
    thread_ = std::thread([this, &stub, request] {
      auto reader = stub.Tune(&context_, request);
      v1::TuneProgress message;
      while (reader->Read(&message)) {
        const std::lock_guard<std::mutex> lock(mu_);
        messages_.push_back(message);
        cv_.notify_all();
      }
      const grpc::Status status = reader->Finish();
      const std::lock_guard<std::mutex> lock(mu_);
      status_ = status;
      finished_ = true;
      cv_.notify_all();
    });
  }
  ~BackgroundTune() {
    context_.TryCancel();
    thread_.join();
  }

  // True once `count` messages arrived (false if the call ended first or 30 s passed).
  bool WaitForMessages(size_t count) {
    std::unique_lock<std::mutex> lock(mu_);
    return cv_.wait_for(lock, std::chrono::seconds(30), [&] {
      return messages_.size() >= count || finished_;
    }) && messages_.size() >= count;
  }
  void Cancel() { context_.TryCancel(); }
  grpc::Status Finish() {
    thread_.join();
    thread_ = std::thread([] {});
    return status_;
  }
  std::vector<v1::TuneProgress> messages() {
    const std::lock_guard<std::mutex> lock(mu_);
    return messages_;
  }

 private:
  grpc::ClientContext context_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<v1::TuneProgress> messages_;  // guarded by mu_
  grpc::Status status_;                     // guarded by mu_
  bool finished_ = false;                   // guarded by mu_
  std::thread thread_;
};

// A session large enough (about 28,000 disks) that tuning it to 0.89 takes seconds.
void CreateLongSession(TestServer& server, const std::string& id) {
  v1::Session session;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.005, id, 11), &session).ok());
}

TEST(TuneTest, ReachesTargetsUpAndDownWithVerifiedFinalState) {
  TestServer server;
  for (const double target : {0.65, 0.45}) {
    SCOPED_TRACE(target);
    v1::Session session;
    const std::string id = target > 0.5 ? "up" : "down";
    ASSERT_TRUE(server.Create(TorusRequest(1, 0.02, id, 5), &session).ok());
    std::vector<v1::TuneProgress> messages;
    const grpc::Status status = server.Tune(TuneRequestFor(session.name(), target), &messages);
    ASSERT_TRUE(status.ok()) << status.error_message();
    ASSERT_FALSE(messages.empty());
    const v1::TuneProgress& last = messages.back();
    EXPECT_TRUE(last.done());
    EXPECT_EQ(last.stop_reason(), v1::STOP_REASON_TARGET_REACHED);
    ExpectValid(last.stats());
    EXPECT_LE(std::abs(last.stats().density() - target), OneDisk(0.02));
    EXPECT_EQ(last.density(), last.stats().density());
    EXPECT_EQ(last.disk_count(), last.stats().disk_count());
    EXPECT_GT(last.revision(), 1);
    EXPECT_EQ(last.stats().revision(), last.revision());
    EXPECT_GT(last.applied(), 0);
    EXPECT_GE(last.attempts(), last.applied());
    // The count moved by exactly the net disks injected and ejected.
    EXPECT_EQ(last.disk_count() - session.stats().disk_count(), last.injected() - last.ejected());
    for (size_t k = 0; k + 1 < messages.size(); ++k) {
      EXPECT_FALSE(messages[k].done());
      EXPECT_EQ(messages[k].stop_reason(), v1::STOP_REASON_UNSPECIFIED);
      EXPECT_FALSE(messages[k].has_stats());
    }
    // GetStats agrees with the final message.
    v1::PackingStats stats;
    ASSERT_TRUE(server.Stats(session.name(), &stats).ok());
    EXPECT_TRUE(MessageDifferencer::Equals(stats, last.stats()));
  }
}

TEST(TuneTest, ProgressMessagesArriveAndAreMonotone) {
  TestServer server;
  CreateLongSession(server, "long");
  std::vector<v1::TuneProgress> messages;
  // About 2.5 s here (neighbour-repeller injection near 0.75); 0.80 would take a minute.
  v1::TuneRequest request = TuneRequestFor("sessions/long", 0.75);
  const auto start = std::chrono::steady_clock::now();
  const grpc::Status status = server.Tune(request, &messages);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_GE(messages.size(), 3u) << "a tune of " << seconds << " s sent too few messages";
  // At most one message every ~100 ms (plus the final one), with some slack for scheduling.
  EXPECT_LE(static_cast<double>(messages.size()), seconds / 0.1 * 1.5 + 2);
  for (size_t k = 1; k < messages.size(); ++k) {
    EXPECT_GE(messages[k].attempts(), messages[k - 1].attempts());
    EXPECT_GE(messages[k].applied(), messages[k - 1].applied());
    EXPECT_GE(messages[k].revision(), messages[k - 1].revision());
    EXPECT_GE(messages[k].elapsed_seconds(), messages[k - 1].elapsed_seconds());
    // Injection only: the count never falls.
    EXPECT_GE(messages[k].disk_count(), messages[k - 1].disk_count());
  }
  EXPECT_NE(messages.front().phase(), v1::TUNE_PHASE_UNSPECIFIED);
  EXPECT_TRUE(messages.back().done());
  EXPECT_LE(std::abs(messages.back().stats().density() - 0.75), OneDisk(0.005));
  ExpectValid(messages.back().stats());
}

TEST(TuneTest, BadRequestsAreInvalidArgumentAndLeaveTheSessionIntact) {
  TestServer server;
  v1::Session session;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.02, "keep", 3), &session).ok());
  struct Case {
    v1::TuneRequest request;
    std::string substring;
  };
  std::vector<Case> cases;
  for (const double target : {kNan, 0.1, 0.95, 0.30, 0.91, 2.0, -0.5}) {
    cases.push_back({TuneRequestFor("sessions/keep", target), "target_density must be"});
  }
  // Values outside the enum (a newer client's, or a raw number on the wire).
  for (const int phase : {7, 99, -1}) {
    cases.push_back({TuneRequestFor("sessions/keep", 0.7, static_cast<v1::TunePhase>(phase)),
                     absl::StrCat("one of the six phases of TunePhase (1 to 6), got ", phase)});
  }
  // A phase that moves the density the wrong way for the target.
  cases.push_back(
      {TuneRequestFor("sessions/keep", 0.7, v1::TUNE_PHASE_EJECT_VOID_DIAMETER), "lowers"});
  cases.push_back(
      {TuneRequestFor("sessions/keep", 0.4, v1::TUNE_PHASE_INJECT_VOID_DIAMETER), "raises"});
  v1::TuneRequest r = TuneRequestFor("sessions/keep", 0.7);
  r.set_max_attempts(-1);
  cases.push_back({r, "max_attempts must be >= 0"});
  r = TuneRequestFor("sessions/keep", 0.7);
  r.set_max_changes(-5);
  cases.push_back({r, "max_changes must be >= 0"});
  for (const double seconds : {-1.0, kNan, std::numeric_limits<double>::infinity(), 1e12}) {
    r = TuneRequestFor("sessions/keep", 0.7);
    r.set_max_seconds(seconds);
    cases.push_back({r, "max_seconds must be in [0, 31536000]"});
  }
  cases.push_back({TuneRequestFor("keep", 0.7), "name must be \"sessions/{id}\""});
  for (const Case& c : cases) {
    SCOPED_TRACE(c.request.ShortDebugString().substr(0, 200));
    std::vector<v1::TuneProgress> messages;
    EXPECT_STATUS(server.Tune(c.request, &messages), grpc::StatusCode::INVALID_ARGUMENT,
                  c.substring);
    EXPECT_TRUE(messages.empty());
  }
  std::vector<v1::TuneProgress> messages;
  EXPECT_STATUS(server.Tune(TuneRequestFor("sessions/nope", 0.7), &messages),
                grpc::StatusCode::NOT_FOUND, "does not exist");

  v1::Session after;
  ASSERT_TRUE(server.Get("sessions/keep", &after).ok());
  EXPECT_TRUE(MessageDifferencer::Equals(after, session));
  EXPECT_EQ(after.revision(), 1);
}

TEST(TuneTest, BudgetsStopExactly) {
  TestServer server;
  v1::Session session;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.01, "budget", 3), &session).ok());
  v1::TuneRequest request = TuneRequestFor(session.name(), 0.8);
  request.set_max_attempts(1000);
  std::vector<v1::TuneProgress> messages;
  ASSERT_TRUE(server.Tune(request, &messages).ok());
  ASSERT_FALSE(messages.empty());
  EXPECT_EQ(messages.back().stop_reason(), v1::STOP_REASON_BUDGET_EXHAUSTED);
  EXPECT_EQ(messages.back().attempts(), 1000);
  ExpectValid(messages.back().stats());

  request.set_max_attempts(0);
  request.set_max_changes(300);
  messages.clear();
  ASSERT_TRUE(server.Tune(request, &messages).ok());
  const v1::TuneProgress& last = messages.back();
  EXPECT_EQ(last.stop_reason(), v1::STOP_REASON_BUDGET_EXHAUSTED);
  // Stops at the first attempt that reaches the budget; one attempt changes a few disks at most.
  EXPECT_GE(last.injected() + last.ejected() + last.moved(), 300);
  EXPECT_LE(last.injected() + last.ejected() + last.moved(), 320);
  ExpectValid(last.stats());
}

TEST(TuneTest, OnePhaseAloneSaturates) {
  TestServer server;
  v1::Session session;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.02, "one", 9), &session).ok());
  std::vector<v1::TuneProgress> messages;
  ASSERT_TRUE(server
                  .Tune(TuneRequestFor(session.name(), 0.89, v1::TUNE_PHASE_INJECT_VOID_DIAMETER),
                        &messages)
                  .ok());
  const v1::TuneProgress& last = messages.back();
  EXPECT_EQ(last.stop_reason(), v1::STOP_REASON_SATURATED);
  EXPECT_EQ(last.phase(), v1::TUNE_PHASE_INJECT_VOID_DIAMETER);
  for (const v1::TuneProgress& m : messages)
    EXPECT_EQ(m.phase(), v1::TUNE_PHASE_INJECT_VOID_DIAMETER);
  // Phase I saturates near 0.75 (paper Table 2), well short of 0.89.
  EXPECT_GT(last.stats().density(), 0.70);
  EXPECT_LT(last.stats().density(), 0.80);
  ExpectValid(last.stats());
}

TEST(TuneTest, SecondTuneAndDeleteWhileTuningAreAborted) {
  TestServer server;
  CreateLongSession(server, "busy");
  BackgroundTune first(server.stub(), TuneRequestFor("sessions/busy", 0.89));
  ASSERT_TRUE(first.WaitForMessages(1));
  std::vector<v1::TuneProgress> messages;
  EXPECT_STATUS(server.Tune(TuneRequestFor("sessions/busy", 0.4), &messages),
                grpc::StatusCode::ABORTED,
                "session sessions/busy is being tuned by another call; wait for it or cancel it");
  EXPECT_TRUE(messages.empty());
  EXPECT_STATUS(server.Delete("sessions/busy"), grpc::StatusCode::ABORTED, "is being tuned");
  // Other sessions tune meanwhile.
  v1::Session other;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.02, "other", 1), &other).ok());
  ASSERT_TRUE(server.Tune(TuneRequestFor("sessions/other", 0.6), &messages).ok());
  first.Cancel();
  EXPECT_EQ(first.Finish().error_code(), grpc::StatusCode::CANCELLED);
  // The claim is released when the server's handler returns, a few ms after the cancel.
  grpc::Status deleted;
  for (int i = 0; i < 200; ++i) {
    deleted = server.Delete("sessions/busy");
    if (deleted.error_code() != grpc::StatusCode::ABORTED) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(deleted.ok()) << deleted.error_message();
}

TEST(TuneTest, ReadsDuringTuningSeeConsistentVerifiedStates) {
  TestServer server;
  CreateLongSession(server, "read");
  BackgroundTune tune(server.stub(), TuneRequestFor("sessions/read", 0.89));
  ASSERT_TRUE(tune.WaitForMessages(1));
  int64_t last_revision = 0;
  int matched = 0;
  for (int round = 0; round < 6; ++round) {
    SCOPED_TRACE(round);
    v1::PackingStats before, after;
    ASSERT_TRUE(server.Stats("sessions/read", &before).ok());
    std::vector<v1::PointsChunk> chunks;
    ASSERT_TRUE(server.Points("sessions/read", &chunks).ok());
    ASSERT_TRUE(server.Stats("sessions/read", &after).ok());
    ExpectValid(before);
    ExpectValid(after);
    EXPECT_GE(before.revision(), last_revision);
    last_revision = after.revision();
    ASSERT_FALSE(chunks.empty());
    const int64_t revision = chunks.front().revision();
    int64_t disks = 0;
    for (const v1::PointsChunk& c : chunks) {
      EXPECT_EQ(c.revision(), revision);
      EXPECT_EQ(c.total(), chunks.front().total());
      disks += c.xyr_size() / 3;
    }
    EXPECT_EQ(disks, chunks.front().total());
    // A torn snapshot (half of one slice, half of another) would hold conflicts.
    std::vector<double> xyr;
    for (const v1::PointsChunk& c : chunks) xyr.insert(xyr.end(), c.xyr().begin(), c.xyr().end());
    EXPECT_GE(MinDistanceOnUnitTorus(xyr, 0.005), 0.005 * (1 - 1e-9));
    EXPECT_GE(revision, before.revision());
    EXPECT_LE(revision, after.revision());
    // Where the stream's revision is a verified one, its disks are exactly that state's.
    for (const v1::PackingStats* s : {&before, &after}) {
      if (s->revision() == revision) {
        ++matched;
        EXPECT_EQ(disks, s->disk_count());
        EXPECT_NEAR(static_cast<double>(disks) * OneDisk(0.005), s->density(), 1e-12);
      }
    }
  }
  EXPECT_GT(last_revision, 1);
  tune.Cancel();
  EXPECT_EQ(tune.Finish().error_code(), grpc::StatusCode::CANCELLED);
  RecordProperty("rounds_with_stream_at_a_stats_revision", matched);
}

TEST(TuneTest, CancelMidTuneLeavesAValidSessionWithItsRevisionAdvanced) {
  TestServer server;
  CreateLongSession(server, "cancel");
  BackgroundTune tune(server.stub(), TuneRequestFor("sessions/cancel", 0.89));
  ASSERT_TRUE(tune.WaitForMessages(2));
  const auto cancelled_at = std::chrono::steady_clock::now();
  tune.Cancel();
  EXPECT_EQ(tune.Finish().error_code(), grpc::StatusCode::CANCELLED);
  // The server stops promptly: a new Tune is accepted (no ABORTED) well within a second.
  std::vector<v1::TuneProgress> messages;
  grpc::Status again;
  for (int i = 0; i < 100; ++i) {
    messages.clear();
    v1::TuneRequest request = TuneRequestFor("sessions/cancel", 0.89);
    request.set_max_attempts(10);
    again = server.Tune(request, &messages);
    if (again.error_code() != grpc::StatusCode::ABORTED) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - cancelled_at).count();
  ASSERT_TRUE(again.ok()) << again.error_message();
  EXPECT_LT(seconds, 1.0);
  v1::PackingStats stats;
  ASSERT_TRUE(server.Stats("sessions/cancel", &stats).ok());
  ExpectValid(stats);
  EXPECT_GT(stats.revision(), 1);
  EXPECT_GT(stats.density(), 0.56);
}

TEST(TuneTest, DeadlineMidTuneIsDeadlineExceededAndTheSessionValid) {
  TestServer server;
  CreateLongSession(server, "deadline");
  std::vector<v1::TuneProgress> messages;
  const auto start = std::chrono::steady_clock::now();
  const grpc::Status status = server.Tune(TuneRequestFor("sessions/deadline", 0.89), &messages,
                                          std::chrono::milliseconds(400));
  EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << status.error_message();
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 2.0);
  EXPECT_FALSE(messages.empty());
  for (const v1::TuneProgress& m : messages) EXPECT_FALSE(m.done());
  // The handler ends a few ms after the deadline; then reads see where it stopped.
  v1::PackingStats stats;
  grpc::Status read;
  for (int i = 0; i < 100; ++i) {
    std::vector<v1::TuneProgress> probe;
    v1::TuneRequest request = TuneRequestFor("sessions/deadline", 0.89);
    request.set_max_attempts(1);
    if (server.Tune(request, &probe).error_code() != grpc::StatusCode::ABORTED) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_TRUE(server.Stats("sessions/deadline", &stats).ok());
  ExpectValid(stats);
  EXPECT_GT(stats.revision(), 1);
}

TEST(TuneTest, MaxSecondsIsABudgetWithAFinalMessage) {
  TestServer server;
  CreateLongSession(server, "seconds");
  v1::TuneRequest request = TuneRequestFor("sessions/seconds", 0.89);
  request.set_max_seconds(0.3);
  std::vector<v1::TuneProgress> messages;
  ASSERT_TRUE(server.Tune(request, &messages).ok());
  const v1::TuneProgress& last = messages.back();
  EXPECT_EQ(last.stop_reason(), v1::STOP_REASON_BUDGET_EXHAUSTED);
  EXPECT_GE(last.elapsed_seconds(), 0.3);
  EXPECT_LT(last.elapsed_seconds(), 0.5);
  ExpectValid(last.stats());
}

TEST(TuneTest, ShutdownAbortStopsATuneWithUnavailable) {
  TestServer server;
  CreateLongSession(server, "abort");
  BackgroundTune tune(server.stub(), TuneRequestFor("sessions/abort", 0.89));
  ASSERT_TRUE(tune.WaitForMessages(1));
  server.mutable_service().AbortCalls();
  const grpc::Status status = tune.Finish();
  EXPECT_STATUS(status, grpc::StatusCode::UNAVAILABLE, "left valid at revision");
}

TEST(TuneTest, SameSeedAndRequestGiveIdenticalPoints) {
  TestServer server;
  std::vector<std::vector<double>> points;
  std::vector<v1::TuneProgress> finals;
  for (const std::string id : {"twin-a", "twin-b"}) {
    v1::Session session;
    ASSERT_TRUE(server.Create(TorusRequest(1, 0.01, id, 21), &session).ok());
    // Up, then down: the second Tune's seed comes from the revision the first one left.
    std::vector<v1::TuneProgress> messages;
    ASSERT_TRUE(server.Tune(TuneRequestFor(session.name(), 0.72), &messages).ok());
    messages.clear();
    ASSERT_TRUE(server.Tune(TuneRequestFor(session.name(), 0.40), &messages).ok());
    finals.push_back(messages.back());
    std::vector<v1::PointsChunk> chunks;
    ASSERT_TRUE(server.Points(session.name(), &chunks).ok());
    std::vector<double> xyr;
    for (const v1::PointsChunk& c : chunks) xyr.insert(xyr.end(), c.xyr().begin(), c.xyr().end());
    points.push_back(std::move(xyr));
  }
  EXPECT_EQ(points[0], points[1]);
  EXPECT_EQ(finals[0].attempts(), finals[1].attempts());
  EXPECT_EQ(finals[0].applied(), finals[1].applied());
  EXPECT_EQ(finals[0].stats().density(), finals[1].stats().density());
  EXPECT_EQ(finals[0].stop_reason(), v1::STOP_REASON_TARGET_REACHED);
  EXPECT_FALSE(points[0].empty());
}

// Sessions at least 256 r_max across are tuned in tile groups, each computed under the session's
// shared lock: reads meanwhile see verified states, and the result is the one without reads.
TEST(TuneTest, TiledSessionsGiveTheSamePointsWithReadsMeanwhile) {
  TestServer server;
  std::vector<std::vector<double>> points;
  for (const std::string id : {"tiled-quiet", "tiled-read"}) {
    v1::Session session;
    ASSERT_TRUE(server.Create(TorusRequest(1, 0.0038, id, 31), &session).ok());
    if (id == "tiled-read") {
      BackgroundTune tune(server.stub(), TuneRequestFor(session.name(), 0.75));
      ASSERT_TRUE(tune.WaitForMessages(1));
      for (int round = 0; round < 3; ++round) {
        v1::PackingStats stats;
        ASSERT_TRUE(server.Stats(session.name(), &stats).ok());
        ExpectValid(stats);
      }
      ASSERT_TRUE(tune.Finish().ok());
      const std::vector<v1::TuneProgress> messages = tune.messages();
      ASSERT_FALSE(messages.empty());
      EXPECT_EQ(messages.back().stop_reason(), v1::STOP_REASON_TARGET_REACHED);
      ExpectValid(messages.back().stats());
    } else {
      std::vector<v1::TuneProgress> messages;
      ASSERT_TRUE(server.Tune(TuneRequestFor(session.name(), 0.75), &messages).ok());
      EXPECT_EQ(messages.back().stop_reason(), v1::STOP_REASON_TARGET_REACHED);
      ExpectValid(messages.back().stats());
    }
    std::vector<v1::PointsChunk> chunks;
    ASSERT_TRUE(server.Points(session.name(), &chunks).ok());
    std::vector<double> xyr;
    for (const v1::PointsChunk& c : chunks) xyr.insert(xyr.end(), c.xyr().begin(), c.xyr().end());
    EXPECT_GT(xyr.size() / 3, 60000u);
    points.push_back(std::move(xyr));
  }
  EXPECT_EQ(points[0], points[1]);
}

}  // namespace
}  // namespace disktune

namespace disktune {
namespace {

// --tune-threads 1: a second Tune waits for the first's turn (doing nothing to its session
// meanwhile), gives up at its deadline, and runs once the turn is free.
TEST(TuneTest, TuneThreadsLetOneTuneRunAtATime) {
  ServerOptions options = TestServer::DefaultOptions();
  options.tune_threads = 1;
  TestServer server(options);
  v1::Session first, second;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.005, "first", 1), &first).ok());
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.005, "second", 2), &second).ok());
  v1::TuneRequest long_tune = TuneRequestFor(first.name(), 0.85);
  long_tune.set_max_seconds(1.5);
  grpc::Status first_status;
  std::thread running([&] {
    std::vector<v1::TuneProgress> messages;
    first_status = server.Tune(long_tune, &messages);
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  std::vector<v1::TuneProgress> messages;
  const grpc::Status waited =
      server.Tune(TuneRequestFor(second.name(), 0.6), &messages, std::chrono::milliseconds(400));
  EXPECT_EQ(waited.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << waited.error_message();
  v1::Session untouched;
  ASSERT_TRUE(server.Get(second.name(), &untouched).ok());
  EXPECT_EQ(untouched.revision(), second.revision());
  running.join();
  EXPECT_TRUE(first_status.ok()) << first_status.error_message();
  messages.clear();
  ASSERT_TRUE(server.Tune(TuneRequestFor(second.name(), 0.6), &messages).ok());
  EXPECT_GT(messages.back().revision(), second.revision());
  EXPECT_TRUE(messages.back().stats().conflict_free() && messages.back().stats().maximal());
}

}  // namespace
}  // namespace disktune

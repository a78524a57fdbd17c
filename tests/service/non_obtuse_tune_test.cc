// Tune with TUNE_OBJECTIVE_NON_OBTUSE behind a real grpc::Server: progress with the obtuse count,
// a verified final message whose mesh figures are GetMesh's, exact codes for bad requests,
// budgets, deadlines and one Tune per session.
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "gmock/gmock.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "tests/service/test_server.h"

namespace disktune {
namespace {

v1::TuneRequest NonObtuse(const std::string& name) {
  v1::TuneRequest request;
  request.set_name(name);
  request.set_objective(v1::TUNE_OBJECTIVE_NON_OBTUSE);
  return request;
}

// GetMesh's first chunk (the figures).
v1::MeshChunk MeshHeader(TestServer& server, const std::string& name) {
  grpc::ClientContext context;
  v1::GetMeshRequest request;
  request.set_name(name);
  auto reader = server.stub().GetMesh(&context, request);
  v1::MeshChunk first, chunk;
  bool have = false;
  while (reader->Read(&chunk)) {
    if (!have) first = chunk;
    have = true;
  }
  EXPECT_TRUE(reader->Finish().ok());
  return first;
}

TEST(NonObtuseTuneTest, EndsWithVerifiedStatsAndTheMeshGetMeshReturns) {
  TestServer server;
  v1::Session session;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.02, "mesh"), &session).ok());
  const v1::MeshChunk before = MeshHeader(server, session.name());
  ASSERT_GT(before.quality().obtuse_count(), 0);
  std::vector<v1::TuneProgress> messages;
  const grpc::Status status = server.Tune(NonObtuse(session.name()), &messages);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_FALSE(messages.empty());
  const v1::TuneProgress& last = messages.back();
  EXPECT_TRUE(last.done());
  EXPECT_EQ(last.phase(), v1::TUNE_PHASE_NON_OBTUSE);
  EXPECT_TRUE(last.stats().conflict_free());
  EXPECT_TRUE(last.stats().maximal());
  EXPECT_EQ(last.stats().revision(), last.revision());
  EXPECT_GT(last.revision(), before.revision());
  const v1::NonObtuseProgress& n = last.non_obtuse();
  EXPECT_EQ(n.initial_quality().obtuse_count(), before.quality().obtuse_count());
  const v1::MeshChunk after = MeshHeader(server, session.name());
  EXPECT_EQ(after.revision(), last.revision());
  EXPECT_EQ(n.quality().obtuse_count(), after.quality().obtuse_count());
  EXPECT_EQ(n.obtuse_count(), after.quality().obtuse_count());
  EXPECT_DOUBLE_EQ(n.quality().max_angle_deg(), after.quality().max_angle_deg());
  EXPECT_EQ(n.obtuse_left_xy_size(), 6 * n.quality().obtuse_count());
  EXPECT_LT(n.quality().obtuse_count(), before.quality().obtuse_count() / 20);
  if (n.quality().obtuse_count() == 0) {
    EXPECT_EQ(last.stop_reason(), v1::STOP_REASON_NON_OBTUSE);
    EXPECT_TRUE(last.stop_detail().empty());
  } else {
    EXPECT_EQ(last.stop_reason(), v1::STOP_REASON_OBTUSE_LEFT);
    EXPECT_THAT(last.stop_detail(), ::testing::HasSubstr("obtuse triangle"));
  }
  EXPECT_GT(n.relocations(), 0);
  for (size_t i = 0; i + 1 < messages.size(); ++i) {
    EXPECT_FALSE(messages[i].done());
    EXPECT_EQ(messages[i].phase(), v1::TUNE_PHASE_NON_OBTUSE);
    EXPECT_EQ(messages[i].stop_reason(), v1::STOP_REASON_UNSPECIFIED);
  }
}

TEST(NonObtuseTuneTest, BadRequestsAreRefusedWithTheirCodes) {
  TestServer server;
  v1::Session torus, plain;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.03, "t"), &torus).ok());
  ASSERT_TRUE(server.Create(WktRequest("POLYGON((0 0, 1 0, 1 1, 0 1, 0 0))", 0.05), &plain).ok());
  std::vector<v1::TuneProgress> messages;
  v1::TuneRequest with_target = NonObtuse(torus.name());
  with_target.set_target_density(0.6);
  EXPECT_STATUS(server.Tune(with_target, &messages), grpc::StatusCode::INVALID_ARGUMENT,
                "target_density must be unset");
  v1::TuneRequest with_phase = NonObtuse(torus.name());
  with_phase.set_phase(v1::TUNE_PHASE_INJECT_VOID_DIAMETER);
  EXPECT_STATUS(server.Tune(with_phase, &messages), grpc::StatusCode::INVALID_ARGUMENT,
                "phase must be TUNE_PHASE_UNSPECIFIED");
  v1::TuneRequest unknown = NonObtuse(torus.name());
  unknown.set_objective(static_cast<v1::TuneObjective>(99));
  EXPECT_STATUS(server.Tune(unknown, &messages), grpc::StatusCode::INVALID_ARGUMENT,
                "objective must be");
  v1::TuneRequest negative = NonObtuse(torus.name());
  negative.set_max_changes(-2);
  EXPECT_STATUS(server.Tune(negative, &messages), grpc::StatusCode::INVALID_ARGUMENT,
                "max_changes must be >= 0");
  EXPECT_STATUS(server.Tune(NonObtuse(plain.name()), &messages),
                grpc::StatusCode::FAILED_PRECONDITION, "boundary-conforming");
  EXPECT_TRUE(messages.empty());
  v1::Session again;
  ASSERT_TRUE(server.Get(torus.name(), &again).ok());
  EXPECT_EQ(again.revision(), torus.revision());
}

TEST(NonObtuseTuneTest, BudgetsDeadlinesAndASecondTune) {
  TestServer server;
  v1::Session session;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.003, "big"), &session).ok());
  std::vector<v1::TuneProgress> messages;
  v1::TuneRequest budget = NonObtuse(session.name());
  budget.set_max_attempts(3);
  ASSERT_TRUE(server.Tune(budget, &messages).ok());
  EXPECT_EQ(messages.back().stop_reason(), v1::STOP_REASON_BUDGET_EXHAUSTED);
  EXPECT_EQ(messages.back().attempts(), 3);
  EXPECT_TRUE(messages.back().stats().maximal());

  messages.clear();
  EXPECT_EQ(server.Tune(NonObtuse(session.name()), &messages, std::chrono::milliseconds(300))
                .error_code(),
            grpc::StatusCode::DEADLINE_EXCEEDED);
  v1::PackingStats stats;
  ASSERT_TRUE(server.Stats(session.name(), &stats).ok());
  EXPECT_TRUE(stats.conflict_free());
  EXPECT_TRUE(stats.maximal());

  // A second Tune while one runs is ABORTED; the first is then cancelled. The timed-out Tune
  // above may hold the session a little longer (the server sees the deadline at its next slice),
  // so the runner starts its Tune again until one streams a message.
  std::mutex mutex;
  std::unique_ptr<grpc::ClientContext> first;
  std::atomic<bool> started{false};
  std::atomic<bool> finished{false};
  std::thread runner([&] {
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (!started && std::chrono::steady_clock::now() < give_up) {
      grpc::ClientContext* context;
      {
        std::lock_guard<std::mutex> lock(mutex);
        first = std::make_unique<grpc::ClientContext>();
        context = first.get();
      }
      auto reader = server.stub().Tune(context, NonObtuse(session.name()));
      v1::TuneProgress message;
      while (reader->Read(&message)) started = true;
      reader->Finish();
      if (!started) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    finished = true;
  });
  while (!started && !finished) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  if (!started) {
    runner.join();
    FAIL() << "no Tune streamed a message within 120 s";
  }
  messages.clear();
  EXPECT_STATUS(server.Tune(NonObtuse(session.name()), &messages), grpc::StatusCode::ABORTED,
                "is being tuned");
  {
    std::lock_guard<std::mutex> lock(mutex);
    first->TryCancel();
  }
  runner.join();
  ASSERT_TRUE(server.Stats(session.name(), &stats).ok());
  EXPECT_TRUE(stats.conflict_free());
  EXPECT_TRUE(stats.maximal());
}

}  // namespace
}  // namespace disktune

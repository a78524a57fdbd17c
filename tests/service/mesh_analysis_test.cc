// GetMesh and Analyze behind a real grpc::Server (in-process channel): the periodic MPS mesh's
// exact counts and angle bounds, chunk sizes, the comparison with the initial packing before and
// after a Tune, the randomness figures of MPS, polygon sessions and bad names.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <set>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "gmock/gmock.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "tests/service/test_server.h"

namespace disktune {
namespace {

grpc::Status Analyze(TestServer& server, const std::string& name, v1::Analysis* out,
                     int max_frequency = 0) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  v1::AnalyzeRequest request;
  request.set_name(name);
  request.set_max_frequency(max_frequency);
  return server.stub().Analyze(&context, request, out);
}

TEST(GetMeshTest, PeriodicMpsMeshHasTwoNTrianglesAndAnglesWithinThirtyAndOneTwenty) {
  TestServer server;
  v1::Session session;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.02, "mps"), &session).ok());
  const int64_t n = session.stats().disk_count();
  std::vector<v1::MeshChunk> chunks;
  const grpc::Status status = server.Mesh("sessions/mps", &chunks);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_FALSE(chunks.empty());
  const v1::MeshQuality& q = chunks[0].quality();
  EXPECT_EQ(q.vertex_count(), n);
  EXPECT_EQ(q.triangle_count(), 2 * n);
  EXPECT_EQ(q.edge_count(), 3 * n);  // Euler characteristic 0: V - E + F = 0
  EXPECT_EQ(q.boundary_edge_count(), 0);
  EXPECT_GE(q.min_angle_deg(), 30 - 1e-6);  // edges >= r, circumradii <= r
  EXPECT_LE(q.max_angle_deg(), 120 + 1e-6);
  EXPECT_EQ(q.obtuse_count() > 0, q.max_angle_deg() > 90 + 1e-9);
  EXPECT_GT(q.l_min(), 0.5 - 1e-9);  // edges in [r, 2r]
  EXPECT_LE(q.l_min(), 1.0);
  EXPECT_EQ(q.edge_length_unit(), 0.02);
  int64_t angle_sum = 0;
  for (const int64_t c : q.angle_histogram().counts()) angle_sum += c;
  EXPECT_EQ(angle_sum, 3 * 2 * n);
  int64_t edge_sum = 0;
  for (const int64_t c : q.edge_length_histogram().counts()) edge_sum += c;
  EXPECT_EQ(edge_sum, 3 * n);
  EXPECT_EQ(q.voronoi_cell_count(), n);
  EXPECT_GE(q.mean_voronoi_aspect(), 2 / std::sqrt(3.0) - 1e-9);
  EXPECT_LE(q.max_voronoi_aspect(), 2 + 1e-9);

  int64_t triangles = 0;
  std::set<std::tuple<int, int, int>> seen;
  for (const v1::MeshChunk& chunk : chunks) {
    EXPECT_EQ(chunk.revision(), session.revision());
    EXPECT_EQ(chunk.triangle_offset(), triangles);
    EXPECT_EQ(chunk.triangle_count(), 2 * n);
    EXPECT_EQ(chunk.vertex_count(), n);
    EXPECT_EQ(chunk.period(), 1.0);
    EXPECT_LE(chunk.ByteSizeLong(), size_t{1} << 20);
    ASSERT_EQ(chunk.triangles_size() % 3, 0);
    ASSERT_EQ(chunk.offsets_size(), 2 * chunk.triangles_size());
    for (int i = 0; i < chunk.triangles_size(); i += 3) {
      for (int k = 0; k < 3; ++k) {
        EXPECT_GE(chunk.triangles(i + k), 0);
        EXPECT_LT(chunk.triangles(i + k), n);
      }
      // The first corner lies in the square.
      EXPECT_EQ(chunk.offsets(2 * i), 0);
      EXPECT_EQ(chunk.offsets(2 * i + 1), 0);
      std::vector<int> v = {chunk.triangles(i), chunk.triangles(i + 1), chunk.triangles(i + 2)};
      std::sort(v.begin(), v.end());
      seen.insert({v[0], v[1], v[2]});
    }
    triangles += chunk.triangles_size() / 3;
  }
  EXPECT_EQ(triangles, 2 * n);
  EXPECT_EQ(static_cast<int64_t>(seen.size()), 2 * n);  // every triangle once

  // An untouched session is its own reference.
  const v1::ReferenceComparison& ref = chunks[0].reference();
  EXPECT_EQ(ref.initial_vertex_count(), n);
  EXPECT_EQ(ref.vertex_count(), n);
  EXPECT_EQ(ref.vertex_count_change_percent(), 0);
  EXPECT_EQ(ref.hausdorff_percent(), 0);
  EXPECT_EQ(ref.rms_percent(), 0);
  EXPECT_EQ(ref.directed_hausdorff_percent(), 0);
}

TEST(GetMeshTest, LargeMeshesComeInChunksUnderOneMebibyte) {
  TestServer server;
  v1::Session session;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.004, "big"), &session).ok());
  const int64_t n = session.stats().disk_count();
  ASSERT_GT(2 * n, 2 * kTrianglesPerChunk);  // at least three chunks
  std::vector<v1::MeshChunk> chunks;
  ASSERT_TRUE(server.Mesh("sessions/big", &chunks).ok());
  EXPECT_EQ(static_cast<int64_t>(chunks.size()),
            (2 * n + kTrianglesPerChunk - 1) / kTrianglesPerChunk);
  int64_t triangles = 0;
  for (size_t i = 0; i < chunks.size(); ++i) {
    EXPECT_LE(chunks[i].ByteSizeLong(), size_t{1} << 20);
    EXPECT_EQ(chunks[i].has_quality(), i == 0);
    EXPECT_EQ(chunks[i].revision(), 1);
    triangles += chunks[i].triangles_size() / 3;
  }
  EXPECT_EQ(triangles, 2 * n);
}

TEST(GetMeshTest, ReferenceComparisonSeesATune) {
  TestServer server;
  v1::Session session;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.02, "tuned"), &session).ok());
  const int64_t n0 = session.stats().disk_count();
  std::vector<v1::TuneProgress> messages;
  const grpc::Status tuned = server.Tune(TuneRequestFor("sessions/tuned", 0.7), &messages);
  ASSERT_TRUE(tuned.ok()) << tuned.error_message();
  ASSERT_FALSE(messages.empty());
  const int64_t n1 = messages.back().disk_count();
  ASSERT_GT(n1, n0);
  std::vector<v1::MeshChunk> chunks;
  ASSERT_TRUE(server.Mesh("sessions/tuned", &chunks).ok());
  const v1::ReferenceComparison& ref = chunks[0].reference();
  EXPECT_EQ(ref.initial_vertex_count(), n0);
  EXPECT_EQ(ref.vertex_count(), n1);
  EXPECT_DOUBLE_EQ(ref.vertex_count_change_percent(), 100.0 * (n1 - n0) / n0);
  EXPECT_GT(ref.vertex_count_change_percent(), 0);
  EXPECT_GT(ref.hausdorff_percent(), 0);
  EXPECT_GT(ref.rms_percent(), 0);
  EXPECT_GE(ref.hausdorff_percent(), ref.rms_percent());
  EXPECT_GE(ref.hausdorff_percent(), ref.directed_hausdorff_percent());
  // Distances stay within about a disk diameter: 2 r / sqrt(2) = 2.8 % of the diagonal.
  EXPECT_LT(ref.hausdorff_percent(), 3.0);
  EXPECT_EQ(chunks[0].quality().triangle_count(), 2 * n1);
  EXPECT_EQ(chunks[0].revision(), messages.back().revision());
}

TEST(GetMeshTest, PolygonMeshIsPlanar) {
  TestServer server;
  v1::Session session;
  v1::CreateSessionRequest request = WktRequest("POLYGON ((0 0, 1 0, 1 1, 0 1))", 0.05);
  request.set_session_id("square");
  ASSERT_TRUE(server.Create(request, &session).ok());
  std::vector<v1::MeshChunk> chunks;
  ASSERT_TRUE(server.Mesh("sessions/square", &chunks).ok());
  ASSERT_EQ(chunks.size(), 1u);
  EXPECT_EQ(chunks[0].period(), 0);
  EXPECT_EQ(chunks[0].offsets_size(), 0);
  EXPECT_GT(chunks[0].triangles_size(), 0);
  EXPECT_EQ(chunks[0].triangles_size(), 3 * chunks[0].quality().triangle_count());
  EXPECT_GT(chunks[0].quality().boundary_edge_count(), 0);
  EXPECT_EQ(chunks[0].quality().vertex_count(), session.stats().disk_count());
}

TEST(GetMeshTest, BadNames) {
  TestServer server;
  std::vector<v1::MeshChunk> chunks;
  EXPECT_STATUS(server.Mesh("mps", &chunks), grpc::StatusCode::INVALID_ARGUMENT,
                "name must be \"sessions/{id}\"");
  EXPECT_STATUS(server.Mesh("sessions/nope", &chunks), grpc::StatusCode::NOT_FOUND, "nope");
  EXPECT_TRUE(chunks.empty());
}

TEST(AnalyzeTest, MpsIsBlueNoiseWithoutOrientationalOrder) {
  TestServer server;
  v1::Session session;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.02, "mps"), &session).ok());
  const int64_t n = session.stats().disk_count();
  v1::Analysis analysis;
  const grpc::Status status = Analyze(server, "sessions/mps", &analysis);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(analysis.revision(), 1);
  EXPECT_EQ(analysis.disk_count(), n);
  EXPECT_EQ(analysis.max_frequency(),
            static_cast<int>(std::ceil(2.5 * std::sqrt(static_cast<double>(n)))));
  ASSERT_EQ(analysis.frequency_size(), analysis.max_frequency());
  EXPECT_EQ(analysis.power_size(), analysis.frequency_size());
  EXPECT_EQ(analysis.anisotropy_db_size(), analysis.frequency_size());
  EXPECT_DOUBLE_EQ(analysis.frequency(0), 1 / std::sqrt(static_cast<double>(n)));
  EXPECT_LT(analysis.low_frequency_power(), 0.1);
  EXPECT_GE(analysis.peak_frequency(), 0.9);
  EXPECT_LE(analysis.peak_frequency(), 1.4);
  EXPECT_GT(analysis.peak_power(), 1);
  EXPECT_LT(analysis.psi6_global(), 0.05);
  EXPECT_GT(analysis.psi6_mean_local(), 0.2);
  EXPECT_LT(analysis.psi6_mean_local(), 0.9);
  EXPECT_TRUE(analysis.spectrum_unavailable_reason().empty());

  v1::Analysis small;
  ASSERT_TRUE(Analyze(server, "sessions/mps", &small, 10).ok());
  EXPECT_EQ(small.max_frequency(), 10);
  EXPECT_EQ(small.frequency_size(), 10);
}

TEST(AnalyzeTest, PolygonGivesPsi6AndAnEmptySpectrum) {
  TestServer server;
  v1::Session session;
  v1::CreateSessionRequest request = WktRequest("POLYGON ((0 0, 1 0, 1 1, 0 1))", 0.03);
  request.set_session_id("square");
  ASSERT_TRUE(server.Create(request, &session).ok());
  v1::Analysis analysis;
  ASSERT_TRUE(Analyze(server, "sessions/square", &analysis).ok());
  EXPECT_EQ(analysis.frequency_size(), 0);
  EXPECT_EQ(analysis.power_size(), 0);
  EXPECT_THAT(analysis.spectrum_unavailable_reason(), ::testing::HasSubstr("periodic square"));
  EXPECT_GT(analysis.psi6_mean_local(), 0);
  EXPECT_LT(analysis.psi6_global(), 0.2);
}

TEST(AnalyzeTest, BadRequests) {
  TestServer server;
  v1::Analysis analysis;
  EXPECT_STATUS(Analyze(server, "sessions/", &analysis), grpc::StatusCode::INVALID_ARGUMENT,
                "name must be");
  EXPECT_STATUS(Analyze(server, "sessions/nope", &analysis), grpc::StatusCode::NOT_FOUND, "nope");
  v1::Session session;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.02, "mps"), &session).ok());
  EXPECT_STATUS(Analyze(server, "sessions/mps", &analysis, -1), grpc::StatusCode::INVALID_ARGUMENT,
                "max_frequency must be >= 0");
  // 43,000 disks at max_frequency 1024 is over the periodogram's work budget.
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.004, "big"), &session).ok());
  EXPECT_STATUS(Analyze(server, "sessions/big", &analysis, 5000),
                grpc::StatusCode::RESOURCE_EXHAUSTED, "max_frequency <=");
}

TEST(MeshAnalysisDeadlineTest, PassedDeadlinesStopTheCalls) {
  TestServer server;
  v1::Session session;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.004, "big"), &session).ok());
  {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(1));
    v1::GetMeshRequest request;
    request.set_name("sessions/big");
    auto reader = server.stub().GetMesh(&context, request);
    v1::MeshChunk chunk;
    while (reader->Read(&chunk)) {
    }
    EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  }
  {
    // About 1e9 operations, over a second: the deadline passes during the periodogram.
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(200));
    v1::AnalyzeRequest request;
    request.set_name("sessions/big");
    request.set_max_frequency(100);
    v1::Analysis analysis;
    EXPECT_EQ(server.stub().Analyze(&context, request, &analysis).error_code(),
              grpc::StatusCode::DEADLINE_EXCEEDED);
  }
  // The session is untouched and still answers.
  std::vector<v1::MeshChunk> chunks;
  ASSERT_TRUE(server.Mesh("sessions/big", &chunks).ok());
  EXPECT_EQ(chunks[0].quality().triangle_count(), 2 * session.stats().disk_count());
}

TEST(MeshAnalysisConcurrencyTest, MeshesDuringATuneAreWholeRevisions) {
  TestServer server;
  v1::Session session;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.01, "busy"), &session).ok());
  std::vector<v1::TuneProgress> messages;
  grpc::Status tuned;
  std::thread tune([&] { tuned = server.Tune(TuneRequestFor("sessions/busy", 0.75), &messages); });
  int meshes = 0;
  for (int i = 0; i < 5; ++i) {
    std::vector<v1::MeshChunk> chunks;
    const grpc::Status status = server.Mesh("sessions/busy", &chunks);
    ASSERT_TRUE(status.ok()) << status.error_message();
    const v1::MeshQuality& q = chunks[0].quality();
    // Every revision a Tune leaves is maximal and conflict-free: a whole periodic mesh.
    EXPECT_EQ(q.triangle_count(), 2 * q.vertex_count());
    EXPECT_EQ(chunks[0].reference().vertex_count(), q.vertex_count());
    EXPECT_GE(q.min_angle_deg(), 0);
    ++meshes;
  }
  tune.join();
  EXPECT_TRUE(tuned.ok()) << tuned.error_message();
  EXPECT_EQ(meshes, 5);
}

TEST(PeriodogramMaxFrequencyTest, DefaultFitsTheBudgetAndExplicitOverItIsRefused) {
  // ceil(2.5 sqrt(N)) while N (m + 1) (2 m + 1) <= 5e10.
  EXPECT_EQ(PeriodogramMaxFrequency(1741, 0).value(), 105);
  EXPECT_EQ(PeriodogramMaxFrequency(10'000, 0).value(), 250);
  EXPECT_EQ(PeriodogramMaxFrequency(100'000, 0).value(), 499);    // 791 would be 1.25e11
  EXPECT_EQ(PeriodogramMaxFrequency(1'000'000, 0).value(), 157);  // 2500 is capped, then fitted
  EXPECT_EQ(PeriodogramMaxFrequency(1, 0).value(), 3);
  EXPECT_EQ(PeriodogramMaxFrequency(1741, 10).value(), 10);
  EXPECT_EQ(PeriodogramMaxFrequency(1741, 5000).value(), kMaxAnalyzeFrequency);
  EXPECT_EQ(PeriodogramMaxFrequency(100'000, 499).value(), 499);
  const absl::StatusOr<int> over = PeriodogramMaxFrequency(100'000, 500);
  EXPECT_EQ(over.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(over.status().message(), ::testing::HasSubstr("max_frequency <= 499 or 0"));
  EXPECT_EQ(PeriodogramMaxFrequency(10, -1).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(MeshAnalysisTest, SessionsOfFewerThanSevenDisksHaveNoPsi6) {
  TestServer server;
  v1::Session session;
  // The torus allows r <= side / 4 (at least about 11 disks); a small polygon holds fewer.
  v1::CreateSessionRequest request = WktRequest("POLYGON ((0 0, 0.4 0, 0 0.4))", 0.3);
  request.set_session_id("tiny");
  const grpc::Status created = server.Create(request, &session);
  ASSERT_TRUE(created.ok()) << created.error_message();
  ASSERT_LT(session.stats().disk_count(), 7);
  v1::Analysis analysis;
  EXPECT_STATUS(Analyze(server, "sessions/tiny", &analysis), grpc::StatusCode::FAILED_PRECONDITION,
                "psi6 needs at least 7 disks");
  std::vector<v1::MeshChunk> chunks;
  ASSERT_TRUE(server.Mesh("sessions/tiny", &chunks).ok());
  ASSERT_EQ(chunks.size(), 1u);
  EXPECT_EQ(chunks[0].quality().vertex_count(), session.stats().disk_count());
  EXPECT_EQ(chunks[0].triangles_size(), 3 * chunks[0].triangle_count());
}

}  // namespace
}  // namespace disktune

// Boundary-conforming sessions behind a real grpc::Server: the flag's validation, the pinned disk
// count, pinned disks surviving Tune, and GetMesh's edges along the boundary.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "gmock/gmock.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "server/engine/domain/domain.h"
#include "server/engine/sampling/boundary_sampling.h"
#include "tests/engine/boundary_test_util.h"
#include "tests/service/test_server.h"

namespace disktune {
namespace {

// An L-shape with a square hole and a 14-degree spike.
constexpr char kWkt[] =
    "POLYGON ((0 0, 1 0, 1 0.4, 0.45 0.4, 0.5 0.95, 0.4 0.4, 0.4 1, 0 1, 0 0), "
    "(0.1 0.1, 0.1 0.3, 0.3 0.3, 0.3 0.1, 0.1 0.1))";

v1::CreateSessionRequest ConformingRequest(const std::string& id, double radius) {
  v1::CreateSessionRequest request = WktRequest(kWkt, radius);
  request.set_session_id(id);
  request.mutable_session()->set_boundary_conforming(true);
  return request;
}

std::vector<Point2> Points(TestServer& server, const std::string& name) {
  std::vector<v1::PointsChunk> chunks;
  EXPECT_TRUE(server.Points(name, &chunks).ok());
  std::vector<Point2> out;
  for (const v1::PointsChunk& c : chunks) {
    for (int k = 0; k + 2 < c.xyr_size(); k += 3) out.push_back({c.xyr(k), c.xyr(k + 1)});
  }
  return out;
}

std::vector<Point2> OnBoundary(const Domain& domain, const std::vector<Point2>& points) {
  std::vector<Point2> out;
  for (const Point2& p : points) {
    if (DistanceToBoundary(domain, p) <= 1e-13) out.push_back(p);
  }
  return out;
}

struct Mesh {
  std::vector<std::array<int32_t, 3>> triangles;
};

grpc::Status GetMesh(TestServer& server, const std::string& name, Mesh* mesh) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  v1::GetMeshRequest request;
  request.set_name(name);
  auto reader = server.stub().GetMesh(&context, request);
  v1::MeshChunk chunk;
  while (reader->Read(&chunk)) {
    for (int k = 0; k + 2 < chunk.triangles_size(); k += 3) {
      mesh->triangles.push_back(
          {chunk.triangles(k), chunk.triangles(k + 1), chunk.triangles(k + 2)});
    }
  }
  return reader->Finish();
}

// Every boundary sub-segment between the pinned points is a mesh edge, and the mesh tiles D.
void ExpectMeshConforms(const Domain& domain, const std::vector<Point2>& pinned,
                        const std::vector<Point2>& points, const Mesh& mesh) {
  std::map<std::pair<double, double>, int32_t> index;
  for (size_t i = 0; i < points.size(); ++i) {
    index[{points[i].x, points[i].y}] = static_cast<int32_t>(i);
  }
  std::set<std::pair<int32_t, int32_t>> edges;
  double area = 0;
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) edges.insert(std::minmax(t[k], t[(k + 1) % 3]));
    const Point2 a = points[t[0]], b = points[t[1]], c = points[t[2]];
    area += Cross(b - a, c - a) / 2;
  }
  const auto segments = BoundarySubsegmentIndices(domain, pinned);
  ASSERT_EQ(segments.size(), pinned.size());  // every ring a closed chain
  int missing = 0;
  for (const auto& [i, j] : segments) {
    const auto a = index.find({pinned[i].x, pinned[i].y});
    const auto b = index.find({pinned[j].x, pinned[j].y});
    ASSERT_NE(a, index.end());
    ASSERT_NE(b, index.end());
    missing += edges.count(std::minmax(a->second, b->second)) == 0;
  }
  EXPECT_EQ(missing, 0);
  EXPECT_NEAR(area, domain.area(), 1e-9 * domain.area());
}

TEST(BoundaryConformingTest, TorusIsRefused) {
  TestServer server;
  v1::CreateSessionRequest request = TorusRequest(1, 0.05, "t");
  request.mutable_session()->set_boundary_conforming(true);
  v1::Session session;
  EXPECT_STATUS(server.Create(request, &session), grpc::StatusCode::INVALID_ARGUMENT,
                "boundary_conforming needs a polygon domain");
}

TEST(BoundaryConformingTest, PinnedDisksAreReportedAndSurviveTune) {
  TestServer server;
  const Domain domain = *Domain::FromWkt(kWkt);
  v1::Session session;
  ASSERT_TRUE(server.Create(ConformingRequest("c", 0.02), &session).ok());
  EXPECT_TRUE(session.boundary_conforming());
  const std::vector<Point2> before = Points(server, "sessions/c");
  const std::vector<Point2> pinned = OnBoundary(domain, before);
  // Vertices (9 + 4) and the edge samples: the disks on the boundary are exactly the pinned ones.
  EXPECT_GT(session.pinned_disk_count(), 13);
  EXPECT_EQ(session.pinned_disk_count(), static_cast<int64_t>(pinned.size()));
  v1::Session got;
  ASSERT_TRUE(server.Get("sessions/c", &got).ok());
  EXPECT_TRUE(got.boundary_conforming());
  EXPECT_EQ(got.pinned_disk_count(), session.pinned_disk_count());

  Mesh mesh;
  ASSERT_TRUE(GetMesh(server, "sessions/c", &mesh).ok());
  ExpectMeshConforms(domain, pinned, before, mesh);

  for (const double target : {0.7, 0.45}) {
    std::vector<v1::TuneProgress> messages;
    const grpc::Status tuned = server.Tune(TuneRequestFor("sessions/c", target), &messages);
    ASSERT_TRUE(tuned.ok()) << tuned.error_message();
    ASSERT_FALSE(messages.empty());
    const v1::TuneProgress& last = messages.back();
    EXPECT_NEAR(last.density(), target, 0.002) << target;
    const std::vector<Point2> after = Points(server, "sessions/c");
    std::set<std::pair<double, double>> present;
    for (const Point2& p : after) present.insert({p.x, p.y});
    for (const Point2& p : pinned) EXPECT_EQ(present.count({p.x, p.y}), 1u) << target;
    ASSERT_TRUE(server.Get("sessions/c", &got).ok());
    EXPECT_EQ(got.pinned_disk_count(), session.pinned_disk_count());
    EXPECT_TRUE(got.stats().conflict_free());
    EXPECT_TRUE(got.stats().maximal());
    Mesh tuned_mesh;
    ASSERT_TRUE(GetMesh(server, "sessions/c", &tuned_mesh).ok());
    ExpectMeshConforms(domain, pinned, after, tuned_mesh);
  }
}

TEST(BoundaryConformingTest, TheDiskCapCountsThePinnedDisks) {
  // Unit square, r = 0.03: MPS estimate 0.547 * 4 / (pi 0.03^2) = 774 disks, boundary bound
  // 4 / 0.03 + 4 = 137. A cap of 800 admits the plain session, not the conforming one.
  ServerOptions options = TestServer::DefaultOptions();
  options.max_disks_per_session = 800;
  TestServer server(options);
  v1::CreateSessionRequest request = WktRequest("POLYGON ((0 0, 1 0, 1 1, 0 1, 0 0))", 0.03);
  v1::Session session;
  EXPECT_TRUE(server.Create(request, &session).ok());
  request.mutable_session()->set_boundary_conforming(true);
  EXPECT_STATUS(server.Create(request, &session), grpc::StatusCode::RESOURCE_EXHAUSTED,
                "over this server's cap of 800");
}

// boundary_max_subsegment: refused without boundary_conforming and outside [1.02, 2] (nothing
// stored), echoed by GetSession, and every sub-segment of the square's pinned disks within it.
TEST(BoundaryConformingTest, MaxSubsegmentIsCheckedAndBoundsTheSubsegments) {
  TestServer server;
  v1::Session session;
  v1::CreateSessionRequest plain = WktRequest(kWkt, 0.02);
  plain.set_session_id("p");
  plain.mutable_session()->set_boundary_max_subsegment(1.414);
  EXPECT_STATUS(server.Create(plain, &session), grpc::StatusCode::INVALID_ARGUMENT,
                "boundary_max_subsegment needs session.boundary_conforming");
  for (const double bad : {0.9, 1.0, 2.5, -1.0, std::nan("")}) {
    v1::CreateSessionRequest request = ConformingRequest("b", 0.02);
    request.mutable_session()->set_boundary_max_subsegment(bad);
    EXPECT_STATUS(server.Create(request, &session), grpc::StatusCode::INVALID_ARGUMENT,
                  "session.boundary_max_subsegment must be 0 (unset) or in [1.02, 2]");
  }
  EXPECT_STATUS(server.Get("sessions/b", &session), grpc::StatusCode::NOT_FOUND, "");

  const std::string square = "POLYGON ((0 0, 1 0, 1 1, 0 1, 0 0))";
  const Domain domain = *Domain::FromWkt(square);
  v1::CreateSessionRequest request = WktRequest(square, 0.02);
  request.set_session_id("s");
  request.mutable_session()->set_boundary_conforming(true);
  request.mutable_session()->set_boundary_max_subsegment(1.414);
  ASSERT_TRUE(server.Create(request, &session).ok());
  EXPECT_DOUBLE_EQ(session.boundary_max_subsegment(), 1.414);
  EXPECT_TRUE(session.stats().conflict_free());
  EXPECT_TRUE(session.stats().maximal());
  v1::Session got;
  ASSERT_TRUE(server.Get("sessions/s", &got).ok());
  EXPECT_DOUBLE_EQ(got.boundary_max_subsegment(), 1.414);
  const std::vector<Point2> pinned = OnBoundary(domain, Points(server, "sessions/s"));
  EXPECT_EQ(static_cast<int64_t>(pinned.size()), session.pinned_disk_count());
  const std::vector<Segment2> segments = BoundarySubsegments(domain, pinned);
  ASSERT_FALSE(segments.empty());
  for (const Segment2& g : segments) {
    EXPECT_LE(Distance(g.a, g.b), 1.414 * 0.02);
    EXPECT_GE(Distance(g.a, g.b), 0.02);
  }
}

TEST(BoundaryConformingTest, PlainPolygonSessionsPinNothing) {
  TestServer server;
  v1::CreateSessionRequest request = WktRequest(kWkt, 0.03);
  request.set_session_id("plain");
  v1::Session session;
  ASSERT_TRUE(server.Create(request, &session).ok());
  EXPECT_FALSE(session.boundary_conforming());
  EXPECT_EQ(session.pinned_disk_count(), 0);
}

}  // namespace
}  // namespace disktune

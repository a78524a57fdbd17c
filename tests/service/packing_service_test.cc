// PackingService behind a real grpc::Server, called through the in-process channel: exact status
// codes and message substrings for bad input, paging, streaming, and that failures leave the
// stored sessions untouched.
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "google/protobuf/util/message_differencer.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "server/service/convert.h"
#include "server/service/packing_service_impl.h"
#include "tests/service/test_server.h"

namespace disktune {
namespace {

using ::google::protobuf::util::MessageDifferencer;
using ::testing::HasSubstr;
using ::testing::MatchesRegex;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// A non-convex polygon with a hole (an L with a square hole in its lower arm).
constexpr char kLWithHoleWkt[] =
    "POLYGON ((0 0, 2 0, 2 1, 1 1, 1 2, 0 2, 0 0), (0.2 0.2, 0.6 0.2, 0.6 0.6, 0.2 0.6, 0.2 0.2))";

TEST(PackingServiceTest, CreateUniformTorusIsVerifiedMaximalAndConflictFree) {
  TestServer server;
  v1::Session session;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.02, "uniform", 42), &session).ok());
  EXPECT_EQ(session.name(), "sessions/uniform");
  EXPECT_EQ(session.seed(), 42u);
  EXPECT_EQ(session.revision(), 1);
  EXPECT_EQ(session.stats().revision(), 1);
  EXPECT_TRUE(session.stats().conflict_free());
  EXPECT_TRUE(session.stats().maximal());
  EXPECT_EQ(session.stats().conflict_count(), 0);
  EXPECT_GE(session.stats().min_distance_ratio(), 1 - 1e-9);
  EXPECT_LE(session.stats().max_gap_ratio(), 1 + 1e-9);
  EXPECT_GT(session.stats().density(), 0.5);
  EXPECT_LT(session.stats().density(), 0.6);
  // N disks of radius r on area 1: density = N pi r^2 / 4.
  EXPECT_NEAR(session.stats().density(), session.stats().disk_count() * M_PI * 0.02 * 0.02 / 4,
              1e-12);
  EXPECT_GT(session.create_time().seconds(), 0);

  v1::Session got;
  ASSERT_TRUE(server.Get("sessions/uniform", &got).ok());
  EXPECT_TRUE(MessageDifferencer::Equals(got, session));
  v1::PackingStats stats;
  ASSERT_TRUE(server.Stats("sessions/uniform", &stats).ok());
  EXPECT_TRUE(MessageDifferencer::Equals(stats, session.stats()));
}

TEST(PackingServiceTest, ServerPicksIdAndSeedWhenUnset) {
  TestServer server;
  v1::CreateSessionRequest request = TorusRequest(1, 0.05);
  request.mutable_session()->clear_seed();
  v1::Session session;
  ASSERT_TRUE(server.Create(request, &session).ok());
  EXPECT_THAT(session.name(), MatchesRegex("sessions/[0-9a-f]{16}"));
  EXPECT_TRUE(session.has_seed());
  EXPECT_TRUE(session.stats().conflict_free() && session.stats().maximal());
}

TEST(PackingServiceTest, VariableSizingsAndPolygonAreVerified) {
  TestServer server;
  std::vector<v1::CreateSessionRequest> requests;
  v1::CreateSessionRequest radial = TorusRequest(1, 1, "radial");
  v1::RadialSizing* r = radial.mutable_session()->mutable_sizing()->mutable_radial();
  r->set_center_x(0.5);
  r->set_center_y(0.5);
  r->set_r_center(0.01);
  r->set_slope(0.05);
  r->set_r_min(0.01);
  r->set_r_max(0.04);
  requests.push_back(radial);
  v1::CreateSessionRequest linear = WktRequest(kLWithHoleWkt, 1);
  linear.set_session_id("linear");
  v1::LinearSizing* l = linear.mutable_session()->mutable_sizing()->mutable_linear();
  l->set_r0(0.02);
  l->set_gradient_x(0.01);
  l->set_r_min(0.02);
  l->set_r_max(0.05);
  requests.push_back(linear);
  v1::CreateSessionRequest polygon = WktRequest(kLWithHoleWkt, 0.03);
  polygon.set_session_id("polygon");
  requests.push_back(polygon);
  for (const v1::CreateSessionRequest& request : requests) {
    v1::Session session;
    const grpc::Status status = server.Create(request, &session);
    ASSERT_TRUE(status.ok()) << request.session_id() << ": " << status.error_message();
    EXPECT_GT(session.stats().disk_count(), 10) << request.session_id();
    EXPECT_TRUE(session.stats().conflict_free()) << request.session_id();
    EXPECT_TRUE(session.stats().maximal()) << request.session_id();
  }
}

TEST(PackingServiceTest, SameSeedGivesSamePoints) {
  TestServer server;
  v1::Session a, b;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.03, "a", 5), &a).ok());
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.03, "b", 5), &b).ok());
  std::vector<v1::PointsChunk> pa, pb;
  ASSERT_TRUE(server.Points("sessions/a", &pa).ok());
  ASSERT_TRUE(server.Points("sessions/b", &pb).ok());
  ASSERT_EQ(pa.size(), pb.size());
  for (size_t i = 0; i < pa.size(); ++i) EXPECT_TRUE(MessageDifferencer::Equals(pa[i], pb[i]));
}

struct BadCase {
  std::string label;
  v1::CreateSessionRequest request;
  grpc::StatusCode code;
  std::string substring;
};

std::vector<BadCase> BadCreateRequests() {
  std::vector<BadCase> cases;
  auto add = [&](std::string label, v1::CreateSessionRequest request, grpc::StatusCode code,
                 std::string substring) {
    cases.push_back({std::move(label), std::move(request), code, std::move(substring)});
  };
  const auto kInvalid = grpc::StatusCode::INVALID_ARGUMENT;
  add("no session", v1::CreateSessionRequest(), kInvalid, "session is required");
  v1::CreateSessionRequest r = TorusRequest(1, 0.05);
  r.mutable_session()->clear_domain();
  add("no domain", r, kInvalid,
      "session.domain is required: set periodic_square, polygon or surface_mesh");
  r = TorusRequest(1, 0.05);
  r.mutable_session()->clear_sizing();
  add("no sizing", r, kInvalid, "session.sizing is required");
  add("nan radius", TorusRequest(1, kNan), kInvalid,
      "session.sizing.uniform.radius must be a finite number, got nan");
  add("inf radius", TorusRequest(1, kInf), kInvalid,
      "session.sizing.uniform.radius must be a finite number, got inf");
  add("negative radius", TorusRequest(1, -1), kInvalid,
      "session.sizing.uniform.radius must be > 0, got -1");
  add("zero radius", TorusRequest(1, 0), kInvalid,
      "session.sizing.uniform.radius must be > 0, got 0");
  add("zero side", TorusRequest(0, 0.05), kInvalid,
      "session.domain.periodic_square.side must be > 0, got 0");
  add("negative side", TorusRequest(-2, 0.05), kInvalid,
      "session.domain.periodic_square.side must be > 0, got -2");
  add("nan side", TorusRequest(kNan, 0.05), kInvalid,
      "session.domain.periodic_square.side must be a finite number");
  add("empty wkt", WktRequest("", 0.05), kInvalid, "session.domain.polygon.wkt must not be empty");
  add("bad wkt", WktRequest("POLYGON ((0 0, 1 0, 1 1", 0.05), kInvalid,
      "session.domain.polygon.wkt: ");
  add("not wkt", WktRequest("CIRCLE (0 0, 1)", 0.05), kInvalid, "session.domain.polygon.wkt: ");
  add("self-intersecting wkt", WktRequest("POLYGON ((0 0, 1 1, 1 0, 0 1, 0 0))", 0.05), kInvalid,
      "session.domain.polygon.wkt: ");
  add("huge wkt", WktRequest(std::string(kMaxWktBytes + 1, ' '), 0.05), kInvalid,
      "session.domain.polygon.wkt must be at most 16777216 bytes");
  r = TorusRequest(1, 0.05);
  v1::LinearSizing* linear = r.mutable_session()->mutable_sizing()->mutable_linear();
  linear->set_r0(0.05);
  linear->set_gradient_x(2);
  linear->set_r_min(0.01);
  linear->set_r_max(0.1);
  add("steep linear", r, kInvalid, "r must be 1-Lipschitz");
  linear->set_gradient_x(0.1);
  linear->set_r_min(0.2);
  add("linear r_max < r_min", r, kInvalid, "session.sizing.linear.r_max must be >= r_min");
  linear->set_r_min(kNan);
  add("linear nan r_min", r, kInvalid, "session.sizing.linear.r_min must be a finite number");
  r = TorusRequest(1, 0.05);
  v1::RadialSizing* radial = r.mutable_session()->mutable_sizing()->mutable_radial();
  radial->set_r_center(0.05);
  radial->set_slope(1.5);
  radial->set_r_min(0.01);
  radial->set_r_max(0.1);
  add("steep radial", r, kInvalid, "session.sizing.radial.slope must be in [-1, 1]");
  r = WktRequest(kLWithHoleWkt, 0.05);
  v1::GridSizing* grid = r.mutable_session()->mutable_sizing()->mutable_grid();
  grid->set_max_x(2);
  grid->set_max_y(2);
  grid->set_nx(2);
  grid->set_ny(2);
  grid->add_values(0.05);
  add("grid value count", r, kInvalid, "session.sizing.grid.values must hold nx * ny = 4 radii");
  grid->add_values(0.05);
  grid->add_values(-0.05);
  grid->add_values(0.05);
  add("grid negative value", r, kInvalid, "session.sizing.grid.values[2] must be > 0");
  // Row-major (j then i): 0.01 -> 2.5 along x over 2 units is a slope of 1.245 > 1.
  for (const double v : {0.01, 2.5, 0.05, 0.05}) grid->add_values(v);
  grid->mutable_values()->erase(grid->mutable_values()->begin(),
                                grid->mutable_values()->begin() + 4);
  add("steep grid", r, kInvalid, "session.sizing");
  // Surfaces: the mesh is validated with the place; what surfaces do not take yet is refused.
  r = TorusRequest(1, 0.05);
  v1::SurfaceMesh* surface = r.mutable_session()->mutable_domain()->mutable_surface_mesh();
  for (const double c : {0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0}) {
    surface->add_vertex_coordinates(c);
  }
  for (const int i : {0, 1, 2}) surface->add_triangle_indices(i);
  {
    v1::CreateSessionRequest radial = r;
    v1::RadialSizing* sizing = radial.mutable_session()->mutable_sizing()->mutable_radial();
    sizing->set_r_center(0.05);
    sizing->set_r_min(0.05);
    sizing->set_r_max(0.05);
    add("surface variable sizing", radial, grpc::StatusCode::UNIMPLEMENTED,
        "session.sizing: surface domains take uniform or per_vertex sizing only for now");
    v1::CreateSessionRequest fibre = r;
    fibre.mutable_session()->mutable_fibre()->set_fibre_radius(0.01);
    add("surface fibre", fibre, kInvalid, "session.fibre needs a torus domain");
    v1::CreateSessionRequest conforming = r;
    conforming.mutable_session()->set_boundary_conforming(true);
    add("surface conforming", conforming, kInvalid, "session.boundary_conforming needs a polygon");
    v1::CreateSessionRequest tiny = r;
    tiny.mutable_session()->mutable_sizing()->mutable_uniform()->set_radius(1e-5);
    add("surface over cap", tiny, grpc::StatusCode::RESOURCE_EXHAUSTED,
        "over this server's cap of 400000; use a larger radius or a smaller surface");
  }
  surface->set_vertex_coordinates(4, kNan);
  add("surface nan", r, kInvalid, "session.domain.surface_mesh: vertex 1 has the coordinate nan");
  surface->set_vertex_coordinates(4, 0);
  surface->set_triangle_indices(2, 3);
  add("surface index", r, kInvalid,
      "session.domain.surface_mesh: triangle 0 (0, 1, 3): index 3 is outside [0, 3)");
  surface->add_triangle_indices(0);
  add("surface index count", r, kInvalid,
      "session.domain.surface_mesh.triangle_indices must hold three indices for each triangle");
  add("estimate over cap", TorusRequest(1, 0.0005), grpc::StatusCode::RESOURCE_EXHAUSTED,
      "over this server's cap of 400000; use a larger radius or a smaller domain");
  add("malformed id", TorusRequest(1, 0.05, "Bad_Id"), kInvalid,
      "session_id must match [a-z][a-z0-9-]{0,62}");
  add("id too long", TorusRequest(1, 0.05, std::string(64, 'a')), kInvalid,
      "session_id must match");
  add("duplicate id", TorusRequest(1, 0.05, "keeper"), grpc::StatusCode::ALREADY_EXISTS,
      "\"sessions/keeper\" already exists");
  return cases;
}

TEST(PackingServiceTest, BadCreateInputIsRejectedAndLeavesSessionsIntact) {
  TestServer server;
  v1::Session keeper;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.04, "keeper"), &keeper).ok());
  for (const BadCase& c : BadCreateRequests()) {
    SCOPED_TRACE(c.label);
    v1::Session out;
    EXPECT_STATUS(server.Create(c.request, &out), c.code, c.substring);
    v1::Session now;
    ASSERT_TRUE(server.Get("sessions/keeper", &now).ok());
    EXPECT_EQ(now.revision(), keeper.revision());
    EXPECT_TRUE(MessageDifferencer::Equals(now.stats(), keeper.stats()));
    v1::ListSessionsResponse list;
    ASSERT_TRUE(server.List(0, "", &list).ok());
    EXPECT_EQ(list.sessions_size(), 1);
  }
}

TEST(PackingServiceTest, NamesMustBeSessionsSlashId) {
  TestServer server;
  v1::Session keeper;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.05, "keeper"), &keeper).ok());
  for (const char* bad : {"", "keeper", "sessions/", "sessions/Keeper", "sessions/a/b",
                          "session/keeper", "sessions/-a", "sessions/keeper "}) {
    SCOPED_TRACE(bad);
    v1::Session session;
    EXPECT_STATUS(server.Get(bad, &session), grpc::StatusCode::INVALID_ARGUMENT,
                  "name must be \"sessions/{id}\"");
    v1::PackingStats stats;
    EXPECT_STATUS(server.Stats(bad, &stats), grpc::StatusCode::INVALID_ARGUMENT, "name must be");
    EXPECT_STATUS(server.Delete(bad), grpc::StatusCode::INVALID_ARGUMENT, "name must be");
    std::vector<v1::PointsChunk> chunks;
    EXPECT_STATUS(server.Points(bad, &chunks), grpc::StatusCode::INVALID_ARGUMENT, "name must be");
    EXPECT_TRUE(chunks.empty());
  }
  v1::Session session;
  EXPECT_STATUS(server.Get("sessions/nope", &session), grpc::StatusCode::NOT_FOUND,
                "session \"sessions/nope\" does not exist");
  v1::PackingStats stats;
  EXPECT_STATUS(server.Stats("sessions/nope", &stats), grpc::StatusCode::NOT_FOUND,
                "does not exist");
  EXPECT_STATUS(server.Delete("sessions/nope"), grpc::StatusCode::NOT_FOUND, "does not exist");
  std::vector<v1::PointsChunk> chunks;
  EXPECT_STATUS(server.Points("sessions/nope", &chunks), grpc::StatusCode::NOT_FOUND,
                "does not exist");
  v1::Session now;
  ASSERT_TRUE(server.Get("sessions/keeper", &now).ok());
  EXPECT_TRUE(MessageDifferencer::Equals(now, keeper));
}

TEST(PackingServiceTest, DeleteThenGetIsNotFound) {
  TestServer server;
  v1::Session session;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.05, "gone"), &session).ok());
  EXPECT_TRUE(server.Delete("sessions/gone").ok());
  EXPECT_STATUS(server.Get("sessions/gone", &session), grpc::StatusCode::NOT_FOUND,
                "does not exist");
  EXPECT_STATUS(server.Delete("sessions/gone"), grpc::StatusCode::NOT_FOUND, "does not exist");
  // The id is free again.
  EXPECT_TRUE(server.Create(TorusRequest(1, 0.05, "gone"), &session).ok());
}

TEST(PackingServiceTest, ListPagesOverSevenSessionsByThree) {
  TestServer server;
  std::vector<std::string> expected;
  for (int i = 0; i < 7; ++i) {
    const std::string id = absl::StrCat("s", i);
    v1::Session session;
    ASSERT_TRUE(server.Create(TorusRequest(1, 0.05, id, i), &session).ok());
    expected.push_back("sessions/" + id);
  }
  std::vector<std::string> seen;
  std::vector<int> page_sizes;
  std::string token;
  do {
    v1::ListSessionsResponse page;
    ASSERT_TRUE(server.List(3, token, &page).ok());
    page_sizes.push_back(page.sessions_size());
    for (const v1::Session& s : page.sessions()) {
      seen.push_back(s.name());
      EXPECT_TRUE(s.stats().conflict_free() && s.stats().maximal()) << s.name();
      EXPECT_EQ(s.revision(), 1);
    }
    token = page.next_page_token();
  } while (!token.empty() && page_sizes.size() < 10);
  EXPECT_EQ(page_sizes, (std::vector<int>{3, 3, 1}));
  EXPECT_EQ(seen, expected);

  v1::ListSessionsResponse all;
  ASSERT_TRUE(server.List(0, "", &all).ok());  // default page size 50
  EXPECT_EQ(all.sessions_size(), 7);
  EXPECT_EQ(all.next_page_token(), "");
  v1::ListSessionsResponse big;
  ASSERT_TRUE(server.List(100000, "", &big).ok());  // coerced to 1000
  EXPECT_EQ(big.sessions_size(), 7);

  v1::ListSessionsResponse bad;
  EXPECT_STATUS(server.List(-1, "", &bad), grpc::StatusCode::INVALID_ARGUMENT,
                "page_size must be >= 0");
  for (const char* token : {"not a token", "s3", "c2Vzc2lvbnMvczM"}) {
    EXPECT_STATUS(server.List(3, token, &bad), grpc::StatusCode::INVALID_ARGUMENT,
                  "page_token is not a token this server issued");
  }
}

TEST(PackingServiceTest, TooManySessionsIsResourceExhausted) {
  ServerOptions options = TestServer::DefaultOptions();
  options.max_sessions = 2;
  TestServer server(options);
  v1::Session session;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.05, "one"), &session).ok());
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.05), &session).ok());
  EXPECT_STATUS(server.Create(TorusRequest(1, 0.05, "three"), &session),
                grpc::StatusCode::RESOURCE_EXHAUSTED, "already holds 2 sessions");
  EXPECT_TRUE(server.Delete("sessions/one").ok());
  EXPECT_TRUE(server.Create(TorusRequest(1, 0.05, "three"), &session).ok());
}

TEST(PackingServiceTest, StreamPointsChunksAreUnderOneMebibyteAndComplete) {
  TestServer server;
  v1::Session session;
  // About 77,000 disks: three chunks.
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.003, "big"), &session).ok());
  const int64_t n = session.stats().disk_count();
  ASSERT_GT(n, 2 * kDisksPerChunk);
  std::vector<v1::PointsChunk> chunks;
  ASSERT_TRUE(server.Points("sessions/big", &chunks).ok());
  ASSERT_EQ(chunks.size(), static_cast<size_t>((n + kDisksPerChunk - 1) / kDisksPerChunk));
  int64_t offset = 0;
  double radius_square_sum = 0;
  for (const v1::PointsChunk& chunk : chunks) {
    EXPECT_LE(chunk.ByteSizeLong(), size_t{1} << 20);
    EXPECT_LE(chunk.xyr_size(), 3 * kDisksPerChunk);
    EXPECT_EQ(chunk.xyr_size() % 3, 0);
    EXPECT_EQ(chunk.offset(), offset);
    EXPECT_EQ(chunk.total(), n);
    EXPECT_EQ(chunk.revision(), session.revision());
    for (int k = 0; k < chunk.xyr_size(); k += 3) {
      EXPECT_GE(chunk.xyr(k), 0);
      EXPECT_LT(chunk.xyr(k), 1);
      EXPECT_GE(chunk.xyr(k + 1), 0);
      EXPECT_LT(chunk.xyr(k + 1), 1);
      ASSERT_EQ(chunk.xyr(k + 2), 0.003);
      radius_square_sum += chunk.xyr(k + 2) * chunk.xyr(k + 2);
    }
    offset += chunk.xyr_size() / 3;
  }
  EXPECT_EQ(offset, n);
  EXPECT_NEAR(M_PI * radius_square_sum / 4, session.stats().density(), 1e-9);
}

TEST(PackingServiceTest, DeadlineStopsSamplingAndStoresNothing) {
  ServerOptions options = TestServer::DefaultOptions();
  options.max_disks_per_session = 5'000'000;
  TestServer server(options);
  v1::Session session;
  // About 2.8 M disks: far more than 5 ms of work.
  EXPECT_EQ(server.Create(TorusRequest(1, 0.0005, "late"), &session, std::chrono::milliseconds(5))
                .error_code(),
            grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_STATUS(server.Get("sessions/late", &session), grpc::StatusCode::NOT_FOUND,
                "does not exist");
  // Shutdown waits for the handler: had it ignored the deadline it would sample and verify all
  // 2.8 M disks (about 10 s) and then store the session.
  EXPECT_LT(server.ShutdownSeconds(), 2.0);
  EXPECT_EQ(server.service().session_count(), 0);
}

TEST(PackingServiceTest, ConcurrentCreatesAndReadsAgree) {
  TestServer server;
  std::vector<std::thread> threads;
  std::vector<int> failures(4, 0);
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      const std::string name = absl::StrCat("sessions/c", t);
      v1::Session created;
      if (!server.Create(TorusRequest(1, 0.02, absl::StrCat("c", t), t), &created).ok()) {
        ++failures[t];
        return;
      }
      for (int k = 0; k < 5; ++k) {
        v1::Session got;
        std::vector<v1::PointsChunk> chunks;
        if (!server.Get(name, &got).ok() || !MessageDifferencer::Equals(got, created) ||
            !server.Points(name, &chunks).ok() || chunks.empty() ||
            chunks[0].total() != created.stats().disk_count()) {
          ++failures[t];
        }
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(failures, (std::vector<int>{0, 0, 0, 0}));
  v1::ListSessionsResponse list;
  ASSERT_TRUE(server.List(0, "", &list).ok());
  EXPECT_EQ(list.sessions_size(), 4);
}

}  // namespace
}  // namespace disktune

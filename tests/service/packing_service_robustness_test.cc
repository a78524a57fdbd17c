// PackingService under hostile and impatient callers: cancellation mid-create, oversized messages,
// and a fixed-seed fuzz of malformed CreateSession requests. Each gets an exact, clean code, the
// store holds only verified sessions, and the server keeps serving.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "gmock/gmock.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "server/service/convert.h"
#include "server/service/packing_service_impl.h"
#include "tests/service/test_server.h"

namespace disktune {
namespace {

using ::testing::HasSubstr;

// A quick create that proves the server still samples, verifies and stores.
void ExpectHealthy(TestServer& server, const std::string& id) {
  v1::Session session;
  const grpc::Status status = server.Create(TorusRequest(1, 0.05, id, 1), &session);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_TRUE(session.stats().conflict_free() && session.stats().maximal());
  v1::Session got;
  EXPECT_TRUE(server.Get("sessions/" + id, &got).ok());
}

TEST(PackingServiceRobustnessTest, ClientCancelStopsCreateAndStoresNothing) {
  ServerOptions options = TestServer::DefaultOptions();
  options.max_disks_per_session = 5'000'000;
  TestServer server(options);
  // About 2.8 M disks: some 10 s of sampling and verification if it ran to the end.
  const v1::CreateSessionRequest request = TorusRequest(1, 0.0005, "cancelled", 3);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(120));
  std::thread canceller([&context] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    context.TryCancel();
  });
  v1::Session session;
  const auto start = std::chrono::steady_clock::now();
  const grpc::Status status = server.stub().CreateSession(&context, request, &session);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  canceller.join();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED) << status.error_message();
  EXPECT_LT(seconds, 2.0);
  EXPECT_STATUS(server.Get("sessions/cancelled", &session), grpc::StatusCode::NOT_FOUND,
                "does not exist");
  ExpectHealthy(server, "after-cancel");
  // The cancelled handler has returned by the time Shutdown does; it stopped promptly (the full
  // work takes seconds) and stored nothing: only the health probe's session is there.
  EXPECT_LT(server.ShutdownSeconds(), 2.0);
  EXPECT_EQ(server.service().session_count(), 1);
}

TEST(PackingServiceRobustnessTest, AbortCallsStopsACreateWithUnavailable) {
  ServerOptions options = TestServer::DefaultOptions();
  options.max_disks_per_session = 5'000'000;
  TestServer server(options);
  std::thread aborter([&server] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    server.mutable_service().AbortCalls();
  });
  v1::Session session;
  const auto start = std::chrono::steady_clock::now();
  const grpc::Status status = server.Create(TorusRequest(1, 0.0005, "aborted", 3), &session);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  aborter.join();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE) << status.error_message();
  EXPECT_THAT(status.error_message(), HasSubstr("the server is shutting down"));
  EXPECT_LT(seconds, 2.0);
  EXPECT_EQ(server.service().session_count(), 0);
}

// Few disks, enormous sampler grid: refused up front instead of costing minutes and gigabytes.
TEST(PackingServiceRobustnessTest, TinySmallestRadiusIsResourceExhausted) {
  TestServer server;  // cap 400,000 disks: a budget of 6.4 M grid cells
  v1::CreateSessionRequest request = TorusRequest(1, 1, "tiny-r-min");
  v1::RadialSizing* radial = request.mutable_session()->mutable_sizing()->mutable_radial();
  radial->set_center_x(0.5);
  radial->set_center_y(0.5);
  radial->set_r_center(1e-4);
  radial->set_slope(1);
  radial->set_r_min(1e-4);
  radial->set_r_max(0.1);
  v1::Session session;
  const auto start = std::chrono::steady_clock::now();
  EXPECT_STATUS(server.Create(request, &session), grpc::StatusCode::RESOURCE_EXHAUSTED,
                "session.sizing: the smallest radius 0.0001 is too small for this domain (1 x 1): "
                "sampling would need a grid of 200024449 cells, over this server's budget of "
                "6400000; raise the smallest radius");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 1.0);
  // The same shape with a sensible r_min is fine.
  radial->set_r_center(0.005);
  radial->set_r_min(0.005);
  const grpc::Status status = server.Create(request, &session);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_TRUE(session.stats().conflict_free() && session.stats().maximal());
}

TEST(PackingServiceRobustnessTest, MessageOverTheReceiveLimitIsResourceExhausted) {
  ServerOptions options = TestServer::DefaultOptions();
  options.max_message_bytes = 4 << 20;
  TestServer server(options, /*client_max_message_bytes=*/64 << 20);
  // Valid WKT padded with spaces to 5 MiB: over the server's 4 MiB limit, refused by gRPC before
  // the handler sees it.
  std::string wkt = "POLYGON ((0 0, 1 0, 1 1, 0 1, 0 0))";
  wkt.append(5 << 20, ' ');
  v1::Session session;
  const grpc::Status status = server.Create(WktRequest(wkt, 0.05), &session);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << status.error_message();
  EXPECT_THAT(status.error_message(), HasSubstr("larger than max"));
  ExpectHealthy(server, "after-big-message");
  EXPECT_EQ(server.service().session_count(), 1);
}

TEST(PackingServiceRobustnessTest, OversizedFieldsHaveExactCodes) {
  ServerOptions options = TestServer::DefaultOptions();
  options.max_message_bytes = 128 << 20;
  TestServer server(options);
  v1::Session session;
  // A WKT over the 16 MiB cap that fits in the message: the field check answers.
  std::string wkt = "POLYGON ((0 0, 1 0, 1 1, 0 1, 0 0))";
  wkt.append(kMaxWktBytes, ' ');
  EXPECT_STATUS(server.Create(WktRequest(wkt, 0.05), &session), grpc::StatusCode::INVALID_ARGUMENT,
                "session.domain.polygon.wkt must be at most 16777216 bytes");
  // A grid with more nodes than allowed, without sending them.
  v1::CreateSessionRequest grid = TorusRequest(1, 0.05);
  grid.mutable_session()->mutable_sizing()->mutable_grid()->set_nx(1 << 13);
  grid.mutable_session()->mutable_sizing()->mutable_grid()->set_ny((1 << 11) + 1);
  EXPECT_STATUS(server.Create(grid, &session), grpc::StatusCode::INVALID_ARGUMENT,
                "session.sizing.grid.nx * session.sizing.grid.ny must be <= 16777216");
  // nx * ny overflowing int32 is caught, not wrapped.
  grid.mutable_session()->mutable_sizing()->mutable_grid()->set_nx(1 << 30);
  grid.mutable_session()->mutable_sizing()->mutable_grid()->set_ny(1 << 30);
  EXPECT_STATUS(server.Create(grid, &session), grpc::StatusCode::INVALID_ARGUMENT,
                "must be <= 16777216");
  // An id and a name far longer than allowed.
  EXPECT_STATUS(server.Create(TorusRequest(1, 0.05, std::string(1 << 20, 'a')), &session),
                grpc::StatusCode::INVALID_ARGUMENT, "session_id must match");
  EXPECT_STATUS(server.Get("sessions/" + std::string(1 << 20, 'a'), &session),
                grpc::StatusCode::INVALID_ARGUMENT, "name must be \"sessions/{id}\"");
  EXPECT_EQ(server.service().session_count(), 0);
}

TEST(PackingServiceRobustnessTest, ListPagesStayUnderTheMessageLimit) {
  ServerOptions options = TestServer::DefaultOptions();
  options.max_message_bytes = 4 << 20;
  TestServer server(options);
  // Three sessions whose WKT (padded with blanks) is 1.5 MiB each: one page of all three would
  // be 4.5 MiB, over the limit; the server cuts pages at half the limit instead.
  std::string wkt = "POLYGON ((0 0, 1 0, 1 1, 0 1, 0 0))";
  wkt.append(3 << 19, ' ');
  for (const char* id : {"a", "b", "c"}) {
    v1::CreateSessionRequest request = WktRequest(wkt, 0.1);
    request.set_session_id(id);
    v1::Session session;
    const grpc::Status status = server.Create(request, &session);
    ASSERT_TRUE(status.ok()) << status.error_message();
  }
  std::vector<std::string> names;
  std::string token;
  int pages = 0;
  do {
    v1::ListSessionsResponse page;
    const grpc::Status status = server.List(0, token, &page);
    ASSERT_TRUE(status.ok()) << status.error_message();
    EXPECT_EQ(page.sessions_size(), 1);
    EXPECT_LE(page.ByteSizeLong(), size_t{2} << 20);
    for (const v1::Session& s : page.sessions()) {
      names.push_back(s.name());
      EXPECT_EQ(s.domain().polygon().wkt().size(), wkt.size());
    }
    token = page.next_page_token();
  } while (!token.empty() && ++pages < 10);
  EXPECT_EQ(names, (std::vector<std::string>{"sessions/a", "sessions/b", "sessions/c"}));
}

// Builds hostile CreateSession requests from a fixed seed: numbers from the IEEE edge cases, WKT
// strings glued from WKT tokens, random oneof combinations, missing parts.
class RequestFuzzer {
 public:
  explicit RequestFuzzer(uint64_t seed) : rng_(seed) {}

  v1::CreateSessionRequest Next() {
    v1::CreateSessionRequest request;
    if (Chance(0.05)) return request;  // empty message
    switch (Pick(8)) {
      case 0:
        request.set_session_id(absl::StrCat("f", Pick(1'000'000)));
        break;
      case 1:
        request.set_session_id(RandomText(Pick(80)));
        break;
      default:
        break;  // server-chosen id
    }
    v1::Session* session = request.mutable_session();
    if (Chance(0.1)) return request;  // empty session
    if (Chance(0.5)) session->set_seed(rng_());
    // Names and output-only fields are ignored, whatever they hold.
    if (Chance(0.1)) session->set_name(RandomText(20));
    if (Chance(0.1)) session->set_revision(static_cast<int64_t>(rng_()));
    switch (Pick(6)) {
      case 0:
        break;  // no domain
      case 1:
      case 2:
        session->mutable_domain()->mutable_periodic_square()->set_side(Chance(0.6) ? 1 : Number());
        break;
      case 3:
        session->mutable_domain()->mutable_polygon()->set_wkt(TokenWkt());
        break;
      default:
        session->mutable_domain()->mutable_polygon()->set_wkt(StarWkt());
        break;
    }
    v1::Sizing* sizing = session->mutable_sizing();
    switch (Pick(7)) {
      case 0:
        session->clear_sizing();
        break;
      case 1:
        sizing->mutable_uniform()->set_radius(Number());
        break;
      case 2:
      case 3:
        sizing->mutable_uniform()->set_radius(Radius());
        break;
      case 4: {
        v1::LinearSizing* l = sizing->mutable_linear();
        l->set_origin_x(Coordinate());
        l->set_origin_y(Coordinate());
        l->set_r0(Radius());
        l->set_gradient_x(Chance(0.7) ? Uniform(-0.5, 0.5) : Number());
        l->set_gradient_y(Chance(0.7) ? Uniform(-0.5, 0.5) : Number());
        l->set_r_min(Radius());
        l->set_r_max(Chance(0.7) ? l->r_min() * Uniform(1, 4) : Number());
        break;
      }
      case 5: {
        v1::RadialSizing* r = sizing->mutable_radial();
        r->set_center_x(Coordinate());
        r->set_center_y(Coordinate());
        r->set_r_center(Radius());
        r->set_slope(Chance(0.7) ? Uniform(-1, 1) : Number());
        r->set_r_min(Radius());
        r->set_r_max(Chance(0.7) ? r->r_min() * Uniform(1, 4) : Number());
        break;
      }
      default: {
        v1::GridSizing* g = sizing->mutable_grid();
        g->set_min_x(Chance(0.7) ? -0.1 : Number());
        g->set_min_y(Chance(0.7) ? -0.1 : Number());
        g->set_max_x(Chance(0.7) ? 1.1 : Number());
        g->set_max_y(Chance(0.7) ? 1.1 : Number());
        g->set_nx(Chance(0.8) ? 1 + Pick(6) : static_cast<int32_t>(rng_()));
        g->set_ny(Chance(0.8) ? 1 + Pick(6) : static_cast<int32_t>(rng_()));
        const int64_t nodes = int64_t{g->nx()} * g->ny();
        const int64_t count = nodes > 0 && nodes <= 64 && Chance(0.8) ? nodes : Pick(70);
        const double base = Radius();
        for (int64_t k = 0; k < count; ++k) {
          g->add_values(Chance(0.9) ? base * Uniform(1, 1.3) : Number());
        }
        break;
      }
    }
    return request;
  }

 private:
  bool Chance(double p) { return std::uniform_real_distribution<double>(0, 1)(rng_) < p; }
  int Pick(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }
  double Uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng_);
  }

  // Any double, weighted to the values that break careless code.
  double Number() {
    constexpr double kEdge[] = {std::numeric_limits<double>::quiet_NaN(),
                                -std::numeric_limits<double>::quiet_NaN(),
                                std::numeric_limits<double>::infinity(),
                                -std::numeric_limits<double>::infinity(),
                                0.0,
                                -0.0,
                                std::numeric_limits<double>::denorm_min(),
                                1e-310,
                                std::numeric_limits<double>::min(),
                                std::numeric_limits<double>::max(),
                                -std::numeric_limits<double>::max(),
                                1e300,
                                1e-300,
                                -1,
                                1,
                                2,
                                0.5};
    if (Chance(0.5)) return kEdge[Pick(std::size(kEdge))];
    if (Chance(0.5)) return Uniform(-2, 2);
    return std::pow(10.0, Uniform(-12, 12)) * (Chance(0.2) ? -1 : 1);
  }
  // Mostly a sensible radius for a unit-sized domain (a few hundred disks at most), sometimes not.
  double Radius() { return Chance(0.85) ? Uniform(0.03, 0.3) : Number(); }
  double Coordinate() { return Chance(0.85) ? Uniform(-1, 2) : Number(); }

  std::string NumberText() {
    switch (Pick(6)) {
      case 0:
        return absl::StrFormat("%.17g", Number());
      case 1:
        return std::vector<std::string>{"nan", "inf",  "-inf", "1e999", "-",     "1e",
                                        ".",   "0x10", "1..2", "+-1",   "1e-400"}[Pick(11)];
      default:
        return absl::StrFormat("%.6g", Uniform(-1, 2));
    }
  }

  std::string RandomText(int length) {
    std::string text;
    for (int k = 0; k < length; ++k) text.push_back(static_cast<char>(32 + Pick(95)));
    return text;
  }

  // A soup of WKT tokens: mostly malformed, occasionally well formed by chance.
  std::string TokenWkt() {
    static const std::vector<std::string> kTokens = {"POLYGON", "MULTIPOLYGON",
                                                     "POINT",   "LINESTRING",
                                                     "EMPTY",   "Z",
                                                     "(",       "(",
                                                     "(",       ")",
                                                     ")",       ")",
                                                     ",",       ",",
                                                     " ",       "  ",
                                                     ";",       "\n"};
    std::string wkt;
    const int count = 1 + Pick(60);
    for (int k = 0; k < count; ++k) {
      wkt += Chance(0.4) ? NumberText() : kTokens[Pick(kTokens.size())];
      if (Chance(0.5)) wkt += ' ';
    }
    if (Chance(0.05)) wkt += RandomText(Pick(40));
    return wkt;
  }

  // A star-shaped (usually non-convex) ring around (0.5, 0.5), sometimes with a hole, a
  // self-crossing, a repeated vertex or a bad coordinate: often valid, often subtly not.
  std::string StarWkt() {
    const int n = 3 + Pick(12);
    std::vector<std::pair<double, double>> ring;
    for (int k = 0; k < n; ++k) {
      const double angle = 2 * M_PI * (k + Uniform(0, 0.8)) / n;
      const double radius = Uniform(0.2, 0.6);
      ring.emplace_back(0.5 + radius * std::cos(angle), 0.5 + radius * std::sin(angle));
    }
    if (Chance(0.1)) std::swap(ring[0], ring[1 + Pick(n - 1)]);  // may cross itself
    if (Chance(0.05)) ring[Pick(n)].first = Number();
    if (Chance(0.05)) ring.push_back(ring.back());  // a repeated vertex
    auto print_ring = [](const std::vector<std::pair<double, double>>& points) {
      std::string text = "(";
      for (const auto& [x, y] : points) absl::StrAppendFormat(&text, "%.17g %.17g, ", x, y);
      absl::StrAppendFormat(&text, "%.17g %.17g)", points[0].first, points[0].second);
      return text;
    };
    std::string wkt = "POLYGON (" + print_ring(ring);
    if (Chance(0.4)) {
      const double h = Uniform(0.02, 0.2);
      const double cx = 0.5 + Uniform(-0.1, 0.1), cy = 0.5 + Uniform(-0.1, 0.1);
      wkt += ", " +
             print_ring({{cx - h, cy - h}, {cx + h, cy - h}, {cx + h, cy + h}, {cx - h, cy + h}});
    }
    return wkt + ")";
  }

  std::mt19937_64 rng_;
};

TEST(PackingServiceRobustnessTest, FuzzedCreateRequestsGetCleanCodesOrVerifiedPackings) {
  ServerOptions options = TestServer::DefaultOptions();
  options.max_disks_per_session = 20'000;  // keeps every accepted request quick
  options.max_sessions = 1000;
  TestServer server(options);
  RequestFuzzer fuzzer(20240611);
  constexpr int kRequests = 400;
  std::map<grpc::StatusCode, int> codes;
  std::vector<std::string> unclean;
  int stored = 0;
  for (int k = 0; k < kRequests; ++k) {
    const v1::CreateSessionRequest request = fuzzer.Next();
    v1::Session session;
    const grpc::Status status = server.Create(request, &session, std::chrono::seconds(30));
    ++codes[status.error_code()];
    const std::string label =
        absl::StrCat("request ", k, ": ", request.ShortDebugString().substr(0, 300));
    switch (status.error_code()) {
      case grpc::StatusCode::OK: {
        const v1::PackingStats& stats = session.stats();
        EXPECT_TRUE(stats.conflict_free()) << label;
        EXPECT_TRUE(stats.maximal()) << label;
        EXPECT_GE(stats.min_distance_ratio(), 1 - 1e-9) << label;
        EXPECT_LE(stats.max_gap_ratio(), 1 + 1e-9) << label;
        EXPECT_GE(stats.disk_count(), 1) << label;
        EXPECT_LE(stats.disk_count(), 4 * options.max_disks_per_session) << label;
        ++stored;
        break;
      }
      case grpc::StatusCode::INVALID_ARGUMENT:
      case grpc::StatusCode::RESOURCE_EXHAUSTED:
      case grpc::StatusCode::OUT_OF_RANGE:
      case grpc::StatusCode::FAILED_PRECONDITION:
        // A clear error names what to fix: never an empty message.
        EXPECT_GT(status.error_message().size(), 10u) << label;
        break;
      default:
        unclean.push_back(
            absl::StrCat(label, " -> code ", status.error_code(), ": ", status.error_message()));
        break;
    }
  }
  EXPECT_THAT(unclean, ::testing::IsEmpty());
  // The mix exercised both paths.
  EXPECT_GE(codes[grpc::StatusCode::OK], 40);
  EXPECT_GE(codes[grpc::StatusCode::INVALID_ARGUMENT], 100);
  EXPECT_EQ(server.service().session_count(), stored);
  ExpectHealthy(server, "after-fuzz");
  for (const auto& [code, count] : codes) {
    std::printf("code %d: %d requests\n", static_cast<int>(code), count);
  }
}

TEST(PackingServiceRobustnessTest, WktThatIsNotUtf8IsRefusedCleanly) {
  TestServer server;
  v1::Session session;
  // proto3 strings must be UTF-8: gRPC cannot parse the request and answers INTERNAL before any
  // handler runs (the disktune CLI refuses such a file itself, with a usage error).
  const grpc::Status status =
      server.Create(WktRequest("POLYGON ((0 0, 1 0, 1 1, 0 1, 0 0)) \xff\xfe", 0.05), &session);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INTERNAL);
  EXPECT_EQ(server.service().session_count(), 0);
  ExpectHealthy(server, "after-utf8");
}

}  // namespace
}  // namespace disktune

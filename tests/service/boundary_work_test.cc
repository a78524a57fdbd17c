// Issue 9: a small valid polygon with a jagged boundary must not tie up a core. Creates whose
// estimated boundary work is over the budget are refused before any sampling, quickly, with the
// estimate in the message; those under it are served.
#include <chrono>
#include <cstdio>
#include <string>

#include "tests/service/test_server.h"

namespace disktune {
namespace {

// The unit square with `teeth` triangular teeth of height `height` along its bottom edge.
std::string SawtoothSquare(int teeth, double height) {
  std::string wkt = "POLYGON((0 0";
  char buffer[128];
  for (int k = 0; k < teeth; ++k) {
    std::snprintf(buffer, sizeof buffer, ", %.17g %.17g, %.17g 0", (k + 0.5) / teeth, height,
                  (k + 1.0) / teeth);
    wkt += buffer;
  }
  return wkt + ", 1 1, 0 1, 0 0))";
}

TEST(BoundaryWorkTest, JaggedBoundariesOverTheBudgetAreRefusedAtOnce) {
  ServerOptions options = TestServer::DefaultOptions();
  options.max_boundary_work_per_session = 1'000'000;
  TestServer server(options);
  // 10^5 teeth 0.3 tall at r = 0.01: about 4.3 10^6 visits.
  v1::CreateSessionRequest jagged = WktRequest(SawtoothSquare(100'000, 0.3), 0.01);
  v1::Session session;
  const auto start = std::chrono::steady_clock::now();
  EXPECT_STATUS(server.Create(jagged, &session), grpc::StatusCode::RESOURCE_EXHAUSTED,
                "edge visits, over this server's budget of 1000000");
  // Parsing and validating 10^5 vertices is most of it.
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(2));
  v1::ListSessionsResponse list;
  ASSERT_TRUE(server.List(10, "", &list).ok());
  EXPECT_EQ(list.sessions_size(), 0);
  // A sawtooth of 10^4 teeth smaller than r is within the default budget and served.
  TestServer defaults;
  v1::Session fine;
  const grpc::Status created =
      defaults.Create(WktRequest(SawtoothSquare(10'000, 0.002), 0.01), &fine);
  ASSERT_TRUE(created.ok()) << created.error_message();
  EXPECT_TRUE(fine.stats().conflict_free() && fine.stats().maximal());
}

}  // namespace
}  // namespace disktune

// The disktune CLI on its own: unreachable servers, help, human-readable output.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "disktune/v1/packing_service.pb.h"
#include "gmock/gmock.h"
#include "google/protobuf/util/json_util.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "tests/integration/integration_test_util.h"

namespace disktune::integration {
namespace {

TEST(DisktuneCliTest, UnreachableServerSaysSo) {
  const TempDir dir;
  // Port 1 on loopback: nothing listens there.
  const RunResult list = RunClient(dir.path(), "127.0.0.1:1", {"list"});
  EXPECT_EQ(list.exit_code, 1);
  EXPECT_THAT(list.err, HasSubstr("error: UNAVAILABLE: "));
  EXPECT_THAT(list.err, HasSubstr("is disktuned running at 127.0.0.1:1?"));
}

TEST(DisktuneCliTest, HelpDocumentsTheSizingSyntax) {
  const TempDir dir;
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"--help"}, std::vector<std::string>{"create", "--help"}}) {
    const RunResult help = RunClient(dir.path(), "", args);
    EXPECT_EQ(help.exit_code, 0) << help.err;
    for (const char* syntax :
         {"--radius R", "linear:ox,oy,r0,gx,gy,rmin,rmax", "radial:cx,cy,rc,slope,rmin,rmax",
          "grid:FILE", "minx miny maxx maxy nx ny", "1-Lipschitz"}) {
      EXPECT_THAT(help.out, HasSubstr(syntax)) << args[0];
    }
  }
  const RunResult create_help = RunClient(dir.path(), "", {"create", "--help"});
  EXPECT_THAT(create_help.out, HasSubstr("--domain-wkt"));
  EXPECT_THAT(create_help.out, HasSubstr("Examples:"));
}

TEST(DisktuneCliTest, HumanOutputIsReadable) {
  const TempDir dir;
  Server server(dir.path());
  ASSERT_GT(server.port(), 0);
  const std::string at = server.address();
  const RunResult empty = RunClient(dir.path(), at, {"list"});
  ASSERT_EQ(empty.exit_code, 0) << empty.err;
  EXPECT_EQ(empty.out, "no sessions\n");

  const RunResult create = RunClient(dir.path(), at,
                                     {"create", "--domain", "torus", "--side", "1", "--radius",
                                      "0.02", "--seed", "9", "--id", "h"});
  ASSERT_EQ(create.exit_code, 0) << create.err;
  EXPECT_EQ(create.out, "sessions/h\n");
  EXPECT_THAT(create.err,
              ::testing::MatchesRegex("created sessions/h: [0-9]+ disks, density 0\\.5[0-9]+, "
                                      "conflict-free, maximal \\(seed 9; sampled in [0-9.]+ s, "
                                      "verified in [0-9.]+ s\\)\n"));

  const RunResult stats = RunClient(dir.path(), at, {"stats", "h"});
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  EXPECT_THAT(stats.out, ::testing::ContainsRegex("disks: +[0-9]+\n"));
  EXPECT_THAT(stats.out, ::testing::ContainsRegex("conflict-free: +yes \\(min distance ratio"));
  EXPECT_THAT(stats.out, ::testing::ContainsRegex("maximal: +yes \\(max gap ratio"));
  EXPECT_THAT(stats.out, ::testing::ContainsRegex("revision: +1\n"));

  const RunResult get = RunClient(dir.path(), at, {"get", "h"});
  ASSERT_EQ(get.exit_code, 0) << get.err;
  EXPECT_THAT(get.out, ::testing::ContainsRegex("name: +sessions/h\n"));
  EXPECT_THAT(get.out, ::testing::ContainsRegex("domain: +torus, side 1\n"));
  EXPECT_THAT(get.out, ::testing::ContainsRegex("sizing: +uniform, radius 0.02\n"));
  EXPECT_THAT(get.out, ::testing::ContainsRegex("seed: +9\n"));

  const RunResult list = RunClient(dir.path(), at, {"list"});
  ASSERT_EQ(list.exit_code, 0) << list.err;
  EXPECT_THAT(list.out, ::testing::StartsWith("NAME "));
  EXPECT_THAT(list.out, ::testing::ContainsRegex(
                            "\nsessions/h +[0-9]+ +0\\.5[0-9]+ +1 yes +yes +torus, side 1 / "
                            "uniform r 0.02\n"));

  // JSON: proto field names, and zero / false fields printed too.
  const RunResult json = RunClient(dir.path(), at, {"get", "h", "--json"});
  ASSERT_EQ(json.exit_code, 0) << json.err;
  for (const char* field : {"\"name\": \"sessions/h\"", "\"periodic_square\"", "\"disk_count\": \"",
                            "\"min_distance_ratio\": ", "\"conflict_count\": \"0\"",
                            "\"generate_seconds\": ", "\"create_time\": \"", "\"seed\": \"9\""}) {
    EXPECT_THAT(json.out, HasSubstr(field));
  }
  EXPECT_THAT(json.out, ::testing::Not(HasSubstr("diskCount")));
  const RunResult del = RunClient(dir.path(), at, {"delete", "h", "--json"});
  EXPECT_EQ(del.exit_code, 0);
  EXPECT_EQ(del.out, "{}\n");
  const RunResult empty_json = RunClient(dir.path(), at, {"list", "--json"});
  EXPECT_THAT(empty_json.out, HasSubstr("\"sessions\": []"));
  EXPECT_THAT(empty_json.out, HasSubstr("\"next_page_token\": \"\""));

  const fs::path latin1 = dir.path() / "latin1.wkt";
  WriteText(latin1, "POLYGON ((0 0, 1 0, 1 1, 0 1, 0 0)) \xe9");
  const RunResult bad_file =
      RunClient(dir.path(), at, {"create", "--domain-wkt", latin1.string(), "--radius", "0.1"});
  EXPECT_EQ(bad_file.exit_code, 2);
  EXPECT_THAT(bad_file.err, HasSubstr("is not UTF-8 text"));
  EXPECT_EQ(server.Terminate(), 0);
}

}  // namespace
}  // namespace disktune::integration

// Sessions through the real CLI and disktuned: create, stats, points, list, delete, bad input,
// concurrent clients.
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

TEST_F(DisktuneTest, UniformTorusCreateStatsAndPoints) {
  const RunResult create = Run({"create", "--domain", "torus", "--side", "1", "--radius", "0.01",
                                "--seed", "3", "--id", "uniform"});
  ASSERT_EQ(create.exit_code, 0) << create.err;
  EXPECT_EQ(create.out, "sessions/uniform\n");

  const RunResult stats = Run({"stats", "uniform", "--json"});
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  ExpectVerifiedStatsJson(stats.out);
  const double density = JsonNumber(stats.out, "density");
  EXPECT_GE(density, 0.5);
  EXPECT_LE(density, 0.6);
  const double disk_count = JsonNumber(stats.out, "disk_count");
  EXPECT_GT(disk_count, 1000);
  // Every field of PackingStats is printed, by its proto name.
  for (const char* field :
       {"disk_count", "density", "conflict_free", "maximal", "min_distance_ratio", "max_gap_ratio",
        "conflict_count", "max_gap_x", "max_gap_y", "revision", "verify_seconds"}) {
    EXPECT_THAT(stats.out, HasSubstr(std::string("\"") + field + "\": ")) << field;
  }

  const fs::path csv = Dir() / "uniform.csv";
  const RunResult points = Run({"points", "sessions/uniform", "--out", csv.string()});
  ASSERT_EQ(points.exit_code, 0) << points.err;
  std::ifstream in(csv);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "x,y,radius");
  int64_t rows = 0;
  int64_t bad_values = 0;
  while (std::getline(in, line)) {
    ++rows;
    std::stringstream fields(line);
    std::string field;
    int count = 0;
    while (std::getline(fields, field, ',')) {
      ++count;
      // Printed with %.17g: reprinting the parsed value gives the same text.
      char reprinted[40];
      std::snprintf(reprinted, sizeof reprinted, "%.17g", std::strtod(field.c_str(), nullptr));
      if (field != reprinted) ++bad_values;
    }
    if (count != 3) ++bad_values;
  }
  EXPECT_EQ(rows, static_cast<int64_t>(disk_count));
  EXPECT_EQ(bad_values, 0);

  // --out - writes the same CSV to stdout.
  const RunResult to_stdout = Run({"points", "uniform", "--out", "-"});
  ASSERT_EQ(to_stdout.exit_code, 0) << to_stdout.err;
  EXPECT_EQ(to_stdout.out, ReadText(csv));
}

TEST_F(DisktuneTest, RadialTorusAndPolygonWithHole) {
  const RunResult radial = Run({"create", "--domain", "torus", "--side", "1", "--sizing",
                                "radial:0.5,0.5,0.01,0.05,0.01,0.04", "--id", "radial", "--json"});
  ASSERT_EQ(radial.exit_code, 0) << radial.err;
  EXPECT_THAT(radial.out, HasSubstr("\"name\": \"sessions/radial\""));
  EXPECT_THAT(radial.out, HasSubstr("\"radial\""));
  const RunResult radial_stats = Run({"stats", "radial", "--json"});
  ASSERT_EQ(radial_stats.exit_code, 0) << radial_stats.err;
  ExpectVerifiedStatsJson(radial_stats.out);

  const fs::path wkt = Dir() / "l_with_hole.wkt";
  WriteText(wkt, kWkt);
  const RunResult polygon =
      Run({"create", "--domain-wkt", wkt.string(), "--radius", "0.03", "--id", "polygon"});
  ASSERT_EQ(polygon.exit_code, 0) << polygon.err;
  EXPECT_EQ(polygon.out, "sessions/polygon\n");
  const RunResult polygon_stats = Run({"stats", "polygon", "--json"});
  ASSERT_EQ(polygon_stats.exit_code, 0) << polygon_stats.err;
  ExpectVerifiedStatsJson(polygon_stats.out);
  EXPECT_GT(JsonNumber(polygon_stats.out, "disk_count"), 100);

  const RunResult get = Run({"get", "polygon"});
  ASSERT_EQ(get.exit_code, 0) << get.err;
  EXPECT_THAT(get.out, ::testing::ContainsRegex("name: +sessions/polygon\n"));
  EXPECT_THAT(get.out, ::testing::ContainsRegex("domain: +polygon \\(95 bytes of WKT\\)\n"));
  EXPECT_THAT(get.out, ::testing::ContainsRegex("maximal: +yes \\(max gap ratio"));
}

TEST_F(DisktuneTest, ListDeleteAndNotFound) {
  for (const char* id : {"list-a", "list-b", "list-c"}) {
    const RunResult r =
        Run({"create", "--domain", "torus", "--side", "1", "--radius", "0.05", "--id", id});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  const RunResult list = Run({"list", "--page-size", "1", "--all"});
  ASSERT_EQ(list.exit_code, 0) << list.err;
  for (const char* name : {"sessions/list-a", "sessions/list-b", "sessions/list-c"}) {
    EXPECT_THAT(list.out, HasSubstr(name));
  }
  EXPECT_THAT(list.out, HasSubstr("NAME"));
  const RunResult one_page = Run({"list", "--page-size", "1", "--json"});
  ASSERT_EQ(one_page.exit_code, 0) << one_page.err;
  EXPECT_THAT(one_page.out, HasSubstr("\"next_page_token\": \""));

  const RunResult del = Run({"delete", "list-b"});
  ASSERT_EQ(del.exit_code, 0) << del.err;
  const RunResult get = Run({"get", "sessions/list-b"});
  EXPECT_EQ(get.exit_code, 1);
  EXPECT_THAT(get.err, HasSubstr("error: NOT_FOUND: "));
  EXPECT_THAT(get.err, HasSubstr("sessions/list-b"));
  const RunResult bad_name = Run({"get", "sessions/Bad"});
  EXPECT_EQ(bad_name.exit_code, 1);
  EXPECT_THAT(bad_name.err, HasSubstr("error: INVALID_ARGUMENT: "));
  const RunResult bad_token = Run({"list", "--page-token", "bogus"});
  EXPECT_EQ(bad_token.exit_code, 1);
  EXPECT_THAT(bad_token.err, HasSubstr("error: INVALID_ARGUMENT: page_token"));
}

TEST_F(DisktuneTest, BadInputFailsWithTheRightCode) {
  const RunResult nan_radius =
      Run({"create", "--domain", "torus", "--side", "1", "--radius", "nan"});
  EXPECT_EQ(nan_radius.exit_code, 1);
  EXPECT_THAT(nan_radius.err,
              HasSubstr("error: INVALID_ARGUMENT: session.sizing.uniform.radius must be a finite"));

  const fs::path bad_wkt = Dir() / "bad.wkt";
  WriteText(bad_wkt, "POLYGON ((0 0, 1 0, 1 1, 0 1, 0 0), (2 2, 3 2");
  const RunResult wkt = Run({"create", "--domain-wkt", bad_wkt.string(), "--radius", "0.1"});
  EXPECT_EQ(wkt.exit_code, 1);
  EXPECT_THAT(wkt.err, HasSubstr("error: INVALID_ARGUMENT: session.domain.polygon.wkt"));

  const fs::path bowtie = Dir() / "bowtie.wkt";
  WriteText(bowtie, "POLYGON ((0 0, 1 1, 1 0, 0 1, 0 0))");
  const RunResult crossing = Run({"create", "--domain-wkt", bowtie.string(), "--radius", "0.1"});
  EXPECT_EQ(crossing.exit_code, 1);
  EXPECT_THAT(crossing.err, HasSubstr("error: INVALID_ARGUMENT: session.domain.polygon.wkt"));

  const RunResult huge = Run({"create", "--domain", "torus", "--side", "1", "--radius", "0.00001"});
  EXPECT_EQ(huge.exit_code, 1);
  EXPECT_THAT(huge.err, HasSubstr("error: RESOURCE_EXHAUSTED: the packing would hold about"));

  const RunResult usage = Run({"create", "--domain", "torus", "--side", "1"});
  EXPECT_EQ(usage.exit_code, 2);
  EXPECT_THAT(usage.err, HasSubstr("error: usage: "));
  const RunResult missing_file =
      Run({"create", "--domain-wkt", (Dir() / "absent.wkt").string(), "--radius", "1"});
  EXPECT_EQ(missing_file.exit_code, 2);
  const RunResult unknown_command = Run({"frobnicate"});
  EXPECT_EQ(unknown_command.exit_code, 2);
  EXPECT_THAT(unknown_command.err, HasSubstr("error: usage: give one command: create, get"));
  const RunResult no_name = Run({"stats"});
  EXPECT_EQ(no_name.exit_code, 2);
  EXPECT_THAT(no_name.err, HasSubstr("error: usage: NAME is required"));
  const RunResult bad_timeout = Run({"list", "--timeout", "-1"});
  EXPECT_EQ(bad_timeout.exit_code, 2);
  EXPECT_THAT(bad_timeout.err, HasSubstr("error: usage: --timeout"));
}

TEST_F(DisktuneTest, FourConcurrentClients) {
  std::vector<std::thread> threads;
  std::vector<std::string> failures(4);
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([t, &failures] {
      const std::string id = "concurrent-" + std::to_string(t);
      const RunResult create = Run({"create", "--domain", "torus", "--side", "1", "--radius",
                                    "0.005", "--seed", std::to_string(t), "--id", id});
      if (create.exit_code != 0) {
        failures[t] = "create: " + create.err;
        return;
      }
      for (int k = 0; k < 3; ++k) {
        const RunResult stats = Run({"stats", id, "--json"});
        const RunResult points = Run({"points", id, "--out", "-"});
        const int64_t rows =
            std::count(points.out.begin(), points.out.end(), '\n') - 1;  // minus the header
        if (stats.exit_code != 0 || points.exit_code != 0 ||
            stats.out.find("\"maximal\": true") == std::string::npos ||
            rows != static_cast<int64_t>(JsonNumber(stats.out, "disk_count"))) {
          failures[t] = "read: " + stats.err + points.err;
        }
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(failures, std::vector<std::string>(4));
}

}  // namespace
}  // namespace disktune::integration

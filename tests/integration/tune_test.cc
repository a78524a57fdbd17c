// Tune through the real CLI and disktuned: density targets, variable sizing, bad requests, SIGINT,
// non-obtuse meshes.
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

TEST_F(DisktuneTest, TuneToATargetThenStatsAreVerified) {
  ASSERT_EQ(Run({"create", "--domain", "torus", "--side", "1", "--radius", "0.01", "--seed", "4",
                 "--id", "tune-up"})
                .exit_code,
            0);
  const RunResult tune = Run({"tune", "tune-up", "--target", "0.7"});
  ASSERT_EQ(tune.exit_code, 0) << tune.err;
  EXPECT_THAT(tune.out, HasSubstr("stopped:             target reached"));
  EXPECT_THAT(tune.out, HasSubstr("conflict-free:       yes"));
  EXPECT_THAT(tune.out, HasSubstr("maximal:             yes"));
  // Not a terminal: no progress bar escapes in the logs.
  EXPECT_EQ(tune.err.find('\r'), std::string::npos);
  const RunResult stats = Run({"stats", "tune-up", "--json"});
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  ExpectVerifiedStatsJson(stats.out);
  EXPECT_NEAR(JsonNumber(stats.out, "density"), 0.7, M_PI * 0.01 * 0.01 / 4);
  EXPECT_GT(JsonNumber(stats.out, "revision"), 1);

  // --json: the final TuneProgress with every field by its proto name, then down again.
  const RunResult json = Run({"tune", "sessions/tune-up", "--target", "0.45", "--json"});
  ASSERT_EQ(json.exit_code, 0) << json.err;
  EXPECT_THAT(json.out, HasSubstr("\"done\": true"));
  EXPECT_THAT(json.out, HasSubstr("\"stop_reason\": \"STOP_REASON_TARGET_REACHED\""));
  for (const char* field : {"phase", "attempts", "applied", "injected", "ejected", "moved",
                            "disk_count", "density", "elapsed_seconds", "revision", "stats"}) {
    EXPECT_THAT(json.out, HasSubstr(std::string("\"") + field + "\": ")) << field;
  }
  ExpectVerifiedStatsJson(json.out);
  EXPECT_NEAR(JsonNumber(json.out, "density"), 0.45, M_PI * 0.01 * 0.01 / 4);
  EXPECT_THAT(json.out, HasSubstr("\"phase\": \"TUNE_PHASE_EJECT_"));
  ASSERT_EQ(Run({"delete", "tune-up"}).exit_code, 0);
}

// Issue 11: variable sizing has two phases each way (paper section 5); through the real server
// the radial torus of the issue goes from MPS (about 0.55) to 0.72 or more and down to 0.36 or
// less (0.666 and 0.378 when neighbour-repeller injection refused variable radii).
TEST_F(DisktuneTest, VariableSizingTunesWithTwoPhasesEachWay) {
  struct Way {
    const char* id;
    const char* target;
    const char* last_phase;
  };
  for (const Way& way : {Way{"radial-up", "0.9", "TUNE_PHASE_INJECT_NEIGHBOR_REPELLER"},
                         Way{"radial-down", "0.3023", "TUNE_PHASE_EJECT_NEIGHBOR_ATTRACTOR"}}) {
    ASSERT_EQ(Run({"create", "--domain", "torus", "--side", "1", "--sizing",
                   "radial:0.5,0.5,0.004,0.03,0.004,0.016", "--seed", "24", "--id", way.id})
                  .exit_code,
              0);
    const RunResult tune = Run({"tune", way.id, "--target", way.target, "--json"});
    ASSERT_EQ(tune.exit_code, 0) << tune.err;
    EXPECT_THAT(tune.out, HasSubstr("\"stop_reason\": \"STOP_REASON_SATURATED\""));
    EXPECT_THAT(tune.out, HasSubstr(std::string("\"phase\": \"") + way.last_phase + "\""));
    ExpectVerifiedStatsJson(tune.out);
    const double density = JsonNumber(tune.out, "density");
    if (std::string(way.target) == "0.9") {
      EXPECT_GE(density, 0.72);
    } else {
      EXPECT_LE(density, 0.36);
    }
    ASSERT_EQ(Run({"delete", way.id}).exit_code, 0);
  }
}

TEST_F(DisktuneTest, TuneRefusesBadRequestsWithInvalidArgument) {
  ASSERT_EQ(
      Run({"create", "--domain", "torus", "--side", "1", "--radius", "0.05", "--id", "tune-bad"})
          .exit_code,
      0);
  const RunResult high = Run({"tune", "tune-bad", "--target", "2"});
  EXPECT_EQ(high.exit_code, 1);
  EXPECT_THAT(high.err, HasSubstr("error: INVALID_ARGUMENT: target_density must be a density in "
                                  "[0.30229989403903629, 0.90689968211710892]"));
  const RunResult phase = Run({"tune", "tune-bad", "--target", "0.6", "--phase", "fastest"});
  EXPECT_EQ(phase.exit_code, 2);
  EXPECT_THAT(phase.err, HasSubstr("--phase must be auto or one of"));
  EXPECT_THAT(phase.err, HasSubstr("inject_neighbor_repeller"));
  EXPECT_THAT(phase.err, HasSubstr("\"fastest\""));
  const RunResult budget = Run({"tune", "tune-bad", "--target", "0.6", "--max-ops", "-3"});
  EXPECT_EQ(budget.exit_code, 1);
  EXPECT_THAT(budget.err, HasSubstr("error: INVALID_ARGUMENT: max_attempts must be >= 0"));
  const RunResult missing = Run({"tune", "tune-bad"});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_THAT(missing.err, HasSubstr("give --target (a density)"));
  const RunResult stats = Run({"stats", "tune-bad", "--json"});
  EXPECT_EQ(JsonNumber(stats.out, "revision"), 1);
  ASSERT_EQ(Run({"delete", "tune-bad"}).exit_code, 0);
}

TEST_F(DisktuneTest, SigintCancelsATuneAndLeavesTheSessionValid) {
  ASSERT_EQ(Run({"create", "--domain", "torus", "--side", "1", "--radius", "0.005", "--seed", "8",
                 "--id", "tune-int"})
                .exit_code,
            0);
  // A tune to 0.89 on ~28,000 disks runs for minutes; SIGINT it after half a second.
  const fs::path out = Dir() / "tune-int.out", err = Dir() / "tune-int.err";
  const pid_t pid =
      Spawn({DISKTUNE_PATH, "--server", server_->address(), "tune", "tune-int", "--target", "0.89"},
            out, err);
  ASSERT_GT(pid, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto interrupted_at = std::chrono::steady_clock::now();
  kill(pid, SIGINT);
  EXPECT_EQ(WaitExitCode(pid), 130);
  EXPECT_LT(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - interrupted_at).count(),
      5.0);
  const std::string text = ReadText(err);
  EXPECT_THAT(text, HasSubstr("interrupted: the tune was cancelled; sessions/tune-int was left "
                              "valid at revision "));
  EXPECT_EQ(ReadText(out), "");
  const RunResult stats = Run({"stats", "tune-int", "--json"});
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  ExpectVerifiedStatsJson(stats.out);
  EXPECT_GT(JsonNumber(stats.out, "revision"), 1);
  EXPECT_GT(JsonNumber(stats.out, "density"), 0.56);
  // The server released the session: it can be tuned (a short budget) and deleted.
  RunResult again;
  for (int i = 0; i < 50; ++i) {
    again = Run({"tune", "tune-int", "--target", "0.89", "--max-ops", "100", "--json"});
    if (again.err.find("ABORTED") == std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_THAT(again.out, HasSubstr("\"stop_reason\": \"STOP_REASON_BUDGET_EXHAUSTED\""));
  ASSERT_EQ(Run({"delete", "tune-int"}).exit_code, 0);
}

TEST_F(DisktuneTest, NonObtuseTuneEndsWithAMeshWithoutObtuseTrianglesOrSaysWhy) {
  const RunResult create = Run({"create", "--domain", "torus", "--side", "1", "--radius", "0.02",
                                "--seed", "5", "--id", "acute"});
  ASSERT_EQ(create.exit_code, 0) << create.err;
  const RunResult before = Run({"mesh", "acute", "--json"});
  ASSERT_EQ(before.exit_code, 0) << before.err;
  const double obtuse_before = JsonNumber(before.out, "obtuse_count");
  EXPECT_GT(obtuse_before, 100);
  const fs::path angles = Dir() / "angles.svg";
  const RunResult tune = Run({"tune", "acute", "--non-obtuse", "--angles-out", angles.string()});
  ASSERT_EQ(tune.exit_code, 0) << tune.err;
  EXPECT_THAT(tune.out, HasSubstr("obtuse triangles:"));
  EXPECT_THAT(tune.out, HasSubstr("relocations"));
  EXPECT_THAT(tune.out, HasSubstr("conflict-free:       yes"));
  EXPECT_THAT(tune.out, HasSubstr("maximal:             yes"));
  EXPECT_THAT(ReadText(angles), HasSubstr("<svg"));
  const RunResult after = Run({"mesh", "acute", "--json"});
  ASSERT_EQ(after.exit_code, 0) << after.err;
  const double obtuse_after = JsonNumber(after.out, "obtuse_count");
  EXPECT_LT(obtuse_after, obtuse_before / 20);
  if (obtuse_after == 0) {
    EXPECT_THAT(tune.out, HasSubstr("non-obtuse (no mesh angle above 90 degrees)"));
  } else {
    EXPECT_THAT(tune.out, HasSubstr("why:"));
  }
  const fs::path picture = Dir() / "acute.svg";
  const RunResult render = Run({"render", "acute", "--what", "mesh", "--out", picture.string()});
  EXPECT_EQ(render.exit_code, 0) << render.err;

  // A plain polygon is refused with the reason; --target and --non-obtuse do not go together.
  const fs::path wkt = Dir() / "square.wkt";
  WriteText(wkt, "POLYGON((0 0, 1 0, 1 1, 0 1, 0 0))");
  ASSERT_EQ(
      Run({"create", "--domain-wkt", wkt.string(), "--radius", "0.05", "--id", "plain"}).exit_code,
      0);
  const RunResult plain = Run({"tune", "plain", "--non-obtuse"});
  EXPECT_EQ(plain.exit_code, 1);
  EXPECT_THAT(plain.err, HasSubstr("FAILED_PRECONDITION"));
  EXPECT_THAT(plain.err, HasSubstr("boundary-conforming"));
  const RunResult both = Run({"tune", "acute", "--non-obtuse", "--target", "0.6"});
  EXPECT_EQ(both.exit_code, 2);
}

}  // namespace
}  // namespace disktune::integration

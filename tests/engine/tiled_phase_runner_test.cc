#include "server/engine/tuning/tiled_phase_runner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <optional>
#include <string>
#include <vector>

#include "server/engine/sampling/boundary_sampling.h"
#include "server/engine/tuning/density_tuner.h"
#include "tests/engine/packing_test_util.h"

namespace disktune {
namespace {

// The unit torus holds 4 x 4 tiles of 64 r at this radius (about 48,000 disks at MPS).
constexpr double kRadius = 0.0038;

std::string Where(TuningPhase phase, uint64_t seed, int group) {
  return std::string(PhaseName(phase)) + " seed " + std::to_string(seed) + " group " +
         std::to_string(group);
}

// Two rounds of the four groups, each from a new origin; the invariants after every group, and
// the outcome counts against the packing.
void RunRounds(Packing& packing, TuningPhase phase, uint64_t seed, int threads) {
  TiledRunOptions options;
  options.threads = threads;
  auto runner = TiledPhaseRunner::Create(packing, options);
  ASSERT_TRUE(runner.ok()) << runner.status();
  TuningRng rng(seed);
  const int64_t start = packing.size();
  int64_t net = 0;
  for (int step = 0; step < 8; ++step) {
    const Point2 origin{UniformUnit(rng), UniformUnit(rng)};
    const TileGroupOutcome g =
        runner->RunGroup(packing, phase, step % 4, origin, 0.2, rng(), RunControl());
    EXPECT_GT(g.attempts, 0);
    EXPECT_FALSE(g.stopped);
    net += g.injected - g.ejected;
    ExpectValid(packing, Where(phase, seed, step));
  }
  EXPECT_EQ(packing.size() - start, net) << PhaseName(phase);
  if (Injects(phase)) {
    EXPECT_GT(packing.size(), start) << PhaseName(phase);
  } else {
    EXPECT_LT(packing.size(), start) << PhaseName(phase);
  }
}

class TiledPhaseTest : public ::testing::TestWithParam<TuningPhase> {};

TEST_P(TiledPhaseTest, EveryGroupLeavesTheTorusConflictFreeAndMaximal) {
  for (const uint64_t seed : {1, 2}) {
    Packing packing = Mps(Torus(), kRadius, seed);
    RunRounds(packing, GetParam(), seed, 2);
  }
}

TEST_P(TiledPhaseTest, EveryGroupLeavesAPolygonWithHolesValid) {
  Packing packing = Mps(FromWktFile("l_shape_holes.wkt"), kRadius, 3);
  RunRounds(packing, GetParam(), 3, 2);
}

INSTANTIATE_TEST_SUITE_P(LocalPhases, TiledPhaseTest,
                         ::testing::Values(TuningPhase::kInjectVoidDiameter,
                                           TuningPhase::kInjectNeighborRepeller,
                                           TuningPhase::kEjectVoidDiameter,
                                           TuningPhase::kEjectNeighborAttractor),
                         [](const auto& info) { return std::string(PhaseName(info.param)); });

TEST(TiledPhaseRunnerTest, VariableRadiiAndPinnedDisksStayValid) {
  const Domain domain = FromWktFile("l_shape_holes.wkt");
  const SizingFunction sizing =
      *SizingFunction::Radial({0.5, 0.5}, 0.0028, 0.004, 0.0028, 0.0038)->BindTo(domain);
  auto packing = SampleBoundaryConformingPacking(domain, sizing, 4);
  ASSERT_TRUE(packing.ok()) << packing.status();
  ASSERT_GT(packing->pinned_count(), 0);
  std::vector<Point2> pinned;
  for (int32_t i = 0; i < packing->size(); ++i) {
    if (packing->pinned(i)) pinned.push_back(packing->center(i));
  }
  RunRounds(*packing, TuningPhase::kInjectVoidDiameter, 4, 2);
  RunRounds(*packing, TuningPhase::kEjectNeighborAttractor, 5, 2);
  RunRounds(*packing, TuningPhase::kEjectVoidDiameter, 6, 2);
  std::vector<Point2> after;
  for (int32_t i = 0; i < packing->size(); ++i) {
    if (packing->pinned(i)) after.push_back(packing->center(i));
  }
  const auto less = [](Point2 a, Point2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); };
  std::sort(pinned.begin(), pinned.end(), less);
  std::sort(after.begin(), after.end(), less);
  EXPECT_EQ(pinned, after);
  EXPECT_EQ(packing->pinned_count(), static_cast<int64_t>(pinned.size()));
}

TEST(TiledPhaseRunnerTest, TheThreadCountDoesNotChangeTheResult) {
  std::vector<Point2> results[2];
  for (const int threads : {1, 3}) {
    Packing packing = Mps(Torus(), kRadius, 6);
    RunRounds(packing, TuningPhase::kInjectNeighborRepeller, 6, threads);
    results[threads == 1 ? 0 : 1] = packing.centers();
  }
  EXPECT_EQ(results[0], results[1]);
}

TEST(TiledPhaseRunnerTest, StopsWhenCancelledWithAValidPacking) {
  Packing packing = Mps(Torus(), kRadius, 7);
  auto runner = TiledPhaseRunner::Create(packing);
  ASSERT_TRUE(runner.ok());
  const std::atomic<bool> cancelled{true};
  const RunControl control(RunControl::Clock::time_point::max(), &cancelled);
  const TileGroupOutcome g =
      runner->RunGroup(packing, TuningPhase::kInjectNeighborRepeller, 0, {0, 0}, 1.0, 1, control);
  EXPECT_TRUE(g.stopped);
  // Each tile stops at its first look at the control, after 31 attempts.
  EXPECT_LE(g.attempts, 4 * 31);
  ExpectValid(packing, "cancelled");
}

TEST(TiledPhaseRunnerTest, RejectsDomainsTooSmallToTile) {
  const Packing packing = Mps(Torus(), 0.01, 1);
  const auto runner = TiledPhaseRunner::Create(packing);
  EXPECT_EQ(runner.status().code(), absl::StatusCode::kFailedPrecondition);
  TiledRunOptions options;
  options.min_tile_side = 8;
  EXPECT_EQ(TiledPhaseRunner::Create(packing, options).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(TiledDensityTunerTest, ReachesTargetsWithinOneDiskOnAnyThreadCount) {
  for (const double target : {0.75, 0.40}) {
    std::vector<Point2> results[2];
    for (const int threads : {1, 2}) {
      Packing packing = Mps(Torus(), kRadius, 8);
      TuningOptions options;
      options.target_density = target;
      options.seed = 9;
      options.threads = threads;
      auto tuner = DensityTuner::Create(packing, options);
      ASSERT_TRUE(tuner.ok()) << tuner.status();
      EXPECT_TRUE(tuner->tiled());
      const TuningResult r = tuner->RunToStop(packing, RunControl());
      EXPECT_EQ(r.stop, TuningStop::kTargetReached) << target;
      EXPECT_NEAR(packing.density(), target, tuner->tolerance()) << target;
      ExpectValid(packing, "tiled tuner to " + std::to_string(target));
      results[threads - 1] = packing.centers();
    }
    EXPECT_EQ(results[0], results[1]) << target;
  }
}

// The service tunes a group's tiles under a shared lock (PrepareTiledGroup) and writes them back
// under an exclusive one (Run): the same packing as one RunToStop.
TEST(TiledDensityTunerTest, PreparedGroupsGiveTheSamePacking) {
  for (const double target : {0.72, 0.42}) {
    Packing whole = Mps(Torus(), kRadius, 10), stepped = Mps(Torus(), kRadius, 10);
    TuningOptions options;
    options.target_density = target;
    options.seed = 12;
    auto a = DensityTuner::Create(whole, options);
    auto b = DensityTuner::Create(stepped, options);
    ASSERT_TRUE(a.ok() && b.ok());
    const TuningResult ra = a->RunToStop(whole, RunControl());
    std::optional<TuningResult> rb;
    int prepared = 0;
    while (!rb) {
      const bool next_tiled = b->NextStepIsTiledGroup(stepped);
      const bool did = b->PrepareTiledGroup(stepped, RunControl());
      EXPECT_EQ(did, next_tiled);
      prepared += did;
      rb = b->Run(stepped, RunControl(), RunControl::Clock::time_point::min());
    }
    EXPECT_GT(prepared, 4) << target;
    EXPECT_EQ(ra.stop, rb->stop);
    EXPECT_EQ(ra.progress.attempts, rb->progress.attempts);
    EXPECT_EQ(whole.centers(), stepped.centers()) << target;
    ExpectValid(stepped, "prepared groups to " + std::to_string(target));
  }
}

}  // namespace
}  // namespace disktune

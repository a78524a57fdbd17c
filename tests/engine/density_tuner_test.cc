#include "server/engine/tuning/density_tuner.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <optional>

#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/packing/packing_verifier.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"
#include "tests/engine/packing_test_util.h"

namespace disktune {
namespace {

// The automatic policy towards `target` until it stops; its tolerance in *tolerance.
TuningResult TuneToStop(Packing& packing, double target, uint64_t seed, double* tolerance) {
  TuningOptions options;
  options.target_density = target;
  options.seed = seed;
  auto tuner = DensityTuner::Create(packing, options);
  EXPECT_TRUE(tuner.ok()) << tuner.status();
  if (!tuner.ok()) return {};
  *tolerance = tuner->tolerance();
  return tuner->RunToStop(packing, RunControl());
}

TEST(DensityTunerTest, ReachesTargetsUpAndDownWithinOneDisk) {
  for (const double target : {0.45, 0.62}) {
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      Packing packing = TorusMps(1.0, 0.02, seed);
      double tolerance = 0;
      const TuningResult result = TuneToStop(packing, target, seed, &tolerance);
      EXPECT_EQ(result.stop, TuningStop::kTargetReached) << TuningStopName(result.stop);
      EXPECT_LE(std::abs(packing.density() - target), tolerance) << packing.density();
      EXPECT_EQ(result.progress.disk_count, packing.size());
      EXPECT_GT(result.progress.applied, 0);
      ExpectValid(packing, "tuned torus");
    }
  }
}

TEST(DensityTunerTest, ToleranceIsOneDisk) {
  Packing packing = TorusMps(1.0, 0.02, 1);
  TuningOptions options;
  options.target_density = 0.5;
  auto tuner = DensityTuner::Create(packing, options);
  ASSERT_TRUE(tuner.ok());
  EXPECT_NEAR(tuner->tolerance(), 3.14159265358979 * 0.02 * 0.02 / 4, 1e-12);
}

TEST(DensityTunerTest, DeterministicForASeed) {
  Packing a = TorusMps(1.0, 0.03, 5), b = TorusMps(1.0, 0.03, 5);
  TuningOptions options;
  options.target_density = 0.6;
  options.seed = 99;
  auto ta = DensityTuner::Create(a, options);
  auto tb = DensityTuner::Create(b, options);
  ASSERT_TRUE(ta.ok() && tb.ok());
  ta->RunToStop(a, RunControl());
  tb->RunToStop(b, RunControl());
  EXPECT_EQ(a.centers(), b.centers());
}

TEST(DensityTunerTest, StopsOnBudgets) {
  Packing packing = TorusMps(1.0, 0.02, 2);
  TuningOptions options;
  options.target_density = 0.7;
  options.max_attempts = 50;
  auto tuner = DensityTuner::Create(packing, options);
  ASSERT_TRUE(tuner.ok());
  const TuningResult r = tuner->RunToStop(packing, RunControl());
  EXPECT_EQ(r.stop, TuningStop::kBudgetExhausted);
  EXPECT_EQ(r.progress.attempts, 50);
  ExpectValid(packing, "tuned torus");

  options.max_attempts = 0;
  options.max_changes = 7;
  auto by_changes = DensityTuner::Create(packing, options);
  ASSERT_TRUE(by_changes.ok());
  const TuningResult c = by_changes->RunToStop(packing, RunControl());
  EXPECT_EQ(c.stop, TuningStop::kBudgetExhausted);
  EXPECT_GE(c.progress.changes(), 7);
  EXPECT_LE(c.progress.changes(), 7 + 40);  // the last attempt may change several disks
}

TEST(DensityTunerTest, StopsOnCancellationAndDeadlineWithAValidPacking) {
  Packing packing = TorusMps(1.0, 0.01, 3);
  TuningOptions options;
  options.target_density = 0.72;
  auto tuner = DensityTuner::Create(packing, options);
  ASSERT_TRUE(tuner.ok());
  std::atomic<bool> cancelled{true};
  const TuningResult r =
      tuner->RunToStop(packing, RunControl(RunControl::Clock::time_point::max(), &cancelled));
  EXPECT_EQ(r.stop, TuningStop::kCancelled);
  std::atomic<bool> never{false};
  const TuningResult d = tuner->RunToStop(
      packing, RunControl(RunControl::Clock::now() + std::chrono::milliseconds(20), &never));
  EXPECT_EQ(d.stop, TuningStop::kDeadlineExceeded);
  EXPECT_GT(d.progress.attempts, 0);
  ExpectValid(packing, "tuned torus");
}

TEST(DensityTunerTest, SlicesResumeWhereTheyEnded) {
  Packing packing = TorusMps(1.0, 0.02, 4);
  TuningOptions options;
  options.target_density = 0.65;
  auto tuner = DensityTuner::Create(packing, options);
  ASSERT_TRUE(tuner.ok());
  int slices = 0;
  std::optional<TuningResult> result;
  while (!result) {
    ++slices;
    result =
        tuner->Run(packing, RunControl(), RunControl::Clock::now() + std::chrono::milliseconds(2));
    ExpectValid(packing, "tuned torus");  // every slice ends on a valid packing
  }
  EXPECT_GT(slices, 1);
  EXPECT_EQ(result->stop, TuningStop::kTargetReached);
}

TEST(DensityTunerTest, SlicedRunsEqualOneRun) {
  // The service cuts tuning into slices by the clock; the result must not depend on where.
  for (const double target : {0.8, 0.4}) {
    Packing whole = TorusMps(1.0, 0.03, 8), sliced = TorusMps(1.0, 0.03, 8);
    TuningOptions options;
    options.target_density = target;
    options.seed = 11;
    auto a = DensityTuner::Create(whole, options);
    auto b = DensityTuner::Create(sliced, options);
    ASSERT_TRUE(a.ok() && b.ok());
    const TuningResult ra = a->RunToStop(whole, RunControl());
    std::optional<TuningResult> rb;
    int slices = 0;
    while (!rb) {
      ++slices;
      rb = b->Run(sliced, RunControl(), RunControl::Clock::now() + std::chrono::microseconds(300));
    }
    EXPECT_GT(slices, 3);
    EXPECT_EQ(ra.stop, rb->stop);
    EXPECT_EQ(ra.progress.attempts, rb->progress.attempts);
    EXPECT_EQ(ra.progress.phase, rb->progress.phase);
    EXPECT_EQ(whole.centers(), sliced.centers());
  }
}

TEST(DensityTunerTest, ANamedPhaseSaturatesAlone) {
  Packing packing = TorusMps(1.0, 0.03, 6);
  TuningOptions options;
  options.target_density = kDensestDensity;
  options.phase = TuningPhase::kInjectVoidDiameter;
  auto tuner = DensityTuner::Create(packing, options);
  ASSERT_TRUE(tuner.ok()) << tuner.status();
  const TuningResult r = tuner->RunToStop(packing, RunControl());
  EXPECT_EQ(r.stop, TuningStop::kSaturated);
  EXPECT_EQ(r.progress.phase, TuningPhase::kInjectVoidDiameter);
  EXPECT_GT(packing.density(), 0.65);
  ExpectValid(packing, "tuned torus");
}

// Variable sizing (paper section 5): two phases each way, void-diameter then neighbour-repeller
// injection and void-diameter then neighbour-attractor ejection, each to its stall; crystal
// growth refuses variable radii. Void-diameter injection alone saturates near 0.67 here.
TEST(DensityTunerTest, VariableSizingRunsTwoPhasesEachWay) {
  const Domain domain = *Domain::PeriodicSquare(1.0);
  const SizingFunction sizing =
      *SizingFunction::Radial({0.5, 0.5}, 0.01, 0.05, 0.01, 0.03)->BindTo(domain);
  for (const uint64_t seed : {1u, 2u}) {
    for (const double target : {kDensestDensity, kSparsestDensity}) {
      Packing packing = *SampleMaximalPoissonDisks(domain, sizing, seed);
      double tolerance = 0;
      const TuningResult r = TuneToStop(packing, target, seed, &tolerance);
      EXPECT_EQ(r.stop, TuningStop::kSaturated) << TuningStopName(r.stop);
      if (target > 0.5) {
        EXPECT_EQ(r.progress.phase, TuningPhase::kInjectNeighborRepeller);
        EXPECT_GE(packing.density(), 0.72) << "seed " << seed;
      } else {
        EXPECT_EQ(r.progress.phase, TuningPhase::kEjectNeighborAttractor);
        EXPECT_LE(packing.density(), 0.36) << "seed " << seed;
      }
      ExpectValid(packing, "tuned torus");
    }
  }
}

TEST(DensityTunerTest, RejectsBadRequests) {
  Packing packing = TorusMps(1.0, 0.03, 7);
  TuningOptions options;
  for (const double bad : {0.2, 0.95, std::nan(""), -1.0}) {
    options.target_density = bad;
    EXPECT_EQ(DensityTuner::Create(packing, options).status().code(),
              absl::StatusCode::kInvalidArgument);
  }
  options.target_density = 0.4;
  options.phase = TuningPhase::kInjectVoidDiameter;  // raises density; the target is below
  const auto wrong_way = DensityTuner::Create(packing, options);
  EXPECT_EQ(wrong_way.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(wrong_way.status().message().find("raises"), std::string::npos);
  options.phase.reset();
  options.max_attempts = -1;
  EXPECT_EQ(DensityTuner::Create(packing, options).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(TuningPhaseTest, NamesRoundTrip) {
  for (const TuningPhase p : kInjectionPhases) EXPECT_EQ(*ParsePhase(PhaseName(p)), p);
  for (const TuningPhase p : kEjectionPhases) EXPECT_EQ(*ParsePhase(PhaseName(p)), p);
  EXPECT_EQ(PhaseName(TuningPhase::kEjectNeighborAttractor), "eject_neighbor_attractor");
  const auto bad = ParsePhase("inject_everything");
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("inject_void_diameter"), std::string::npos);
}

}  // namespace
}  // namespace disktune

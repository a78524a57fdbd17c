#include "server/engine/phases/eject_crystal_growth.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "server/engine/domain/sizing_function.h"
#include "server/engine/packing/packing_verifier.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"
#include "server/engine/tuning/density_tuner.h"
#include "tests/engine/packing_test_util.h"

namespace disktune {
namespace {

// Runs a named phase through the tuner until it stalls (the tuner's measured stall).
TuningResult RunPhaseToStall(Packing& packing, TuningPhase phase, uint64_t seed) {
  TuningOptions options;
  options.target_density = kSparsestDensity;
  options.phase = phase;
  options.seed = seed;
  auto tuner = DensityTuner::Create(packing, options);
  EXPECT_TRUE(tuner.ok()) << tuner.status();
  return tuner->RunToStop(packing, RunControl());
}

// From MPS through phases I and II to their stalls: phase III's starting state.
Packing AfterPhaseTwo(double r, uint64_t seed) {
  Packing packing = Mps(Torus(), r, seed);
  RunPhaseToStall(packing, TuningPhase::kEjectVoidDiameter, seed);
  RunPhaseToStall(packing, TuningPhase::kEjectNeighborAttractor, seed + 1);
  return packing;
}

// Frozen disks form a lattice: no two closer than its spacing, which is sqrt(3) r or, for the
// lattice the torus holds a whole number of times, a little less.
void ExpectCrystal(const Packing& packing, const CrystalGrowthEjection& phase) {
  EXPECT_LE(phase.lattice_spacing(), std::sqrt(3.0) * packing.max_radius() * (1 + 1e-12));
  EXPECT_GE(phase.lattice_spacing(), 1.6 * packing.max_radius());
  const double s = phase.lattice_spacing() * (1 - 1e-5);
  std::vector<int32_t> frozen;
  for (int32_t i = 0; i < packing.size(); ++i) {
    if (phase.frozen(i)) frozen.push_back(i);
  }
  ASSERT_EQ(static_cast<int64_t>(frozen.size()), phase.frozen_count());
  for (size_t a = 0; a < frozen.size(); ++a) {
    for (size_t b = a + 1; b < frozen.size(); ++b) {
      ASSERT_GE(
          packing.domain().SquaredDistance(packing.center(frozen[a]), packing.center(frozen[b])),
          s * s);
    }
  }
}

TEST(CrystalGrowthEjectionTest, RefusesVariableRadii) {
  Packing packing(Torus(), RadialTorusSizing());
  packing.Add({0.5, 0.5});
  EXPECT_EQ(CrystalGrowthEjection::Create(packing).status().code(),
            absl::StatusCode::kFailedPrecondition);
}

TEST(CrystalGrowthEjectionTest, InvariantsAfterEveryAttemptFromPhaseTwoSaturation) {
  for (const uint64_t seed : {1u, 2u, 3u}) {
    Packing packing = AfterPhaseTwo(0.025, seed);
    auto phase = CrystalGrowthEjection::Create(packing);
    ASSERT_TRUE(phase.ok()) << phase.status();
    TuningRng rng(seed);
    const double start = packing.density();
    int applied = 0;
    for (int k = 0; k < 2000; ++k) {
      const int64_t before = packing.size();
      const std::vector<Point2> centers = packing.centers();
      const PhaseAttempt a = phase->Attempt(packing, rng);
      ASSERT_EQ(packing.size(), before - a.ejected + a.injected) << "attempt " << k;
      if (!a.applied) {
        ASSERT_EQ(packing.centers(), centers) << "an idle attempt changed disks";
      }
      applied += a.applied ? 1 : 0;
      ExpectValid(packing, "seed " + std::to_string(seed) + " attempt " + std::to_string(k));
      if (HasFatalFailure()) return;
    }
    ExpectCrystal(packing, *phase);
    if (HasFatalFailure()) return;
    std::printf("  seed %llu: %.4f -> %.4f, %d applied, %lld frozen, %zu attractors\n",
                static_cast<unsigned long long>(seed), start, packing.density(), applied,
                static_cast<long long>(phase->frozen_count()), phase->attractor_count());
    EXPECT_GE(phase->frozen_count(), 50);  // a grown crystal
    // Never denser; how soon it gets sparser depends on where the first crystal starts (within
    // 2000 attempts here for seeds 1 and 3, later for seed 2: SaturatesAtTheCommensurateLattice
    // shows where it ends).
    EXPECT_LE(packing.density(), start);
  }
}

TEST(CrystalGrowthEjectionTest, DeterministicForASeed) {
  Packing a = AfterPhaseTwo(0.025, 21);
  Packing b = AfterPhaseTwo(0.025, 21);
  ASSERT_EQ(a.centers(), b.centers());
  auto pa = CrystalGrowthEjection::Create(a);
  auto pb = CrystalGrowthEjection::Create(b);
  ASSERT_TRUE(pa.ok() && pb.ok());
  TuningRng ra(99), rb(99);
  for (int k = 0; k < 3000; ++k) {
    pa->Attempt(a, ra);
    pb->Attempt(b, rb);
  }
  EXPECT_EQ(a.centers(), b.centers());
  EXPECT_EQ(pa->frozen_count(), pb->frozen_count());
}

// Phases I, II and III each to its measured stall, on an r = 0.02 torus (about 1100 disks after
// phase II): phase III grows the lattice the unit torus holds 29 x 34 times (density 0.3098),
// below the paper's 0.31 (Table 2), and reaches it whole.
TEST(CrystalGrowthEjectionTest, SaturatesAtTheCommensurateLattice) {
  for (const uint64_t seed : {31u, 32u}) {
    Packing packing = AfterPhaseTwo(0.02, seed);
    const double after_two = packing.density();
    const TuningResult three = RunPhaseToStall(packing, TuningPhase::kEjectCrystalGrowth, seed + 2);
    std::printf("  seed %llu: phase II %.4f -> phase III %.4f (%lld attempts), %lld disks\n",
                static_cast<unsigned long long>(seed), after_two, packing.density(),
                static_cast<long long>(three.progress.attempts),
                static_cast<long long>(packing.size()));
    EXPECT_LE(packing.density(), 0.31);
    EXPECT_EQ(packing.size(), 29 * 34);
    ExpectValid(packing, "phase III saturation");
  }
}

// Without the commensurate lattice the crystal of side sqrt(3) r cannot close around the torus:
// it meets itself along a disordered seam and stays above the lattice the torus holds.
TEST(CrystalGrowthEjectionTest, SideSqrt3LatticeLeavesASeam) {
  Packing packing = AfterPhaseTwo(0.02, 32);
  CrystalGrowthEjectionOptions options;
  options.commensurate_lattice = false;
  auto phase = CrystalGrowthEjection::Create(packing, options);
  ASSERT_TRUE(phase.ok());
  EXPECT_NEAR(phase->lattice_spacing(), std::sqrt(3.0) * 0.02, 1e-15);
  TuningRng rng(7);
  for (int k = 0; k < 40000; ++k) phase->Attempt(packing, rng);
  ExpectValid(packing, "side sqrt(3) r crystal");
  EXPECT_GT(packing.density(), 0.3098 + 0.003);
}

// The same at r = 0.01 (about 4500 disks after phase II): slow, run by hand.
TEST(CrystalGrowthEjectionTest, DISABLED_SaturatesNearPaperLevelAtR001) {
  for (const uint64_t seed : {31u, 32u, 33u}) {
    const auto t0 = std::chrono::steady_clock::now();
    Packing packing = AfterPhaseTwo(0.01, seed);
    const double after_two = packing.density();
    const auto t1 = std::chrono::steady_clock::now();
    const TuningResult three = RunPhaseToStall(packing, TuningPhase::kEjectCrystalGrowth, seed + 2);
    const auto t2 = std::chrono::steady_clock::now();
    std::printf(
        "  seed %llu: phase II %.4f (%.2f s) -> phase III %.4f (%lld attempts, %lld applied, "
        "%.2f s), %lld disks\n",
        static_cast<unsigned long long>(seed), after_two,
        std::chrono::duration<double>(t1 - t0).count(), packing.density(),
        static_cast<long long>(three.progress.attempts),
        static_cast<long long>(three.progress.applied),
        std::chrono::duration<double>(t2 - t1).count(), static_cast<long long>(packing.size()));
    EXPECT_LE(packing.density(), 0.335);
    ExpectValid(packing, "phase III saturation");
  }
}

// The automatic policy (I, then II, then III on measured stalls): the sparsest it reaches on an
// r = 0.02 torus, and the target 0.35 within one disk's density.
TEST(CrystalGrowthEjectionTest, AutoTunerSparsest) {
  for (const uint64_t seed : {1u, 2u}) {
    Packing packing = Mps(Torus(), 0.02, seed);
    TuningOptions options;
    options.target_density = kSparsestDensity;
    options.seed = seed;
    auto tuner = DensityTuner::Create(packing, options);
    ASSERT_TRUE(tuner.ok()) << tuner.status();
    const TuningResult result = tuner->RunToStop(packing, RunControl());
    std::printf("  seed %llu: sparsest %.4f (%s, %lld attempts)\n",
                static_cast<unsigned long long>(seed), packing.density(),
                std::string(TuningStopName(result.stop)).c_str(),
                static_cast<long long>(result.progress.attempts));
    EXPECT_LE(packing.density(), 0.335);
    ExpectValid(packing, "auto tuner sparsest");
  }
}

TEST(CrystalGrowthEjectionTest, AutoTunerReaches035) {
  for (const uint64_t seed : {1u, 2u, 3u}) {
    Packing packing = Mps(Torus(), 0.02, seed);
    TuningOptions options;
    options.target_density = 0.35;
    options.seed = seed;
    auto tuner = DensityTuner::Create(packing, options);
    ASSERT_TRUE(tuner.ok()) << tuner.status();
    const TuningResult result = tuner->RunToStop(packing, RunControl());
    EXPECT_EQ(result.stop, TuningStop::kTargetReached)
        << TuningStopName(result.stop) << " at " << packing.density();
    EXPECT_LE(std::abs(packing.density() - 0.35), tuner->tolerance()) << packing.density();
    ExpectValid(packing, "auto tuner 0.35");
  }
}

}  // namespace
}  // namespace disktune

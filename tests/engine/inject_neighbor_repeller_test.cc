#include "server/engine/phases/inject_neighbor_repeller.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "server/engine/domain/sizing_function.h"
#include "server/engine/packing/packing_verifier.h"
#include "server/engine/phases/inject_void_diameter.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"
#include "server/engine/tuning/density_tuner.h"
#include "tests/engine/packing_test_util.h"

namespace disktune {
namespace {

// Runs phase I until a window of N attempts injects fewer than max(1, N / 2000) disks.
void SaturatePhaseI(Packing& packing, TuningRng& rng) {
  auto phase = VoidDiameterInjection::Create(packing);
  ASSERT_TRUE(phase.ok()) << phase.status();
  while (true) {
    const int64_t n0 = packing.size();
    for (int64_t k = 0; k < std::max<int64_t>(2000, n0); ++k) phase->Attempt(packing, rng);
    if (static_cast<double>(packing.size() - n0) < std::max(1.0, 0.0005 * n0)) return;
  }
}

// Runs `attempts` attempts, verifying after every one and checking the bookkeeping; more than
// `min_applied` of them must change the packing.
void RunAndCheck(Packing& packing, uint64_t seed, int attempts, const std::string& name,
                 double min_applied = 0.5) {
  auto phase = NeighborRepellerInjection::Create(packing);
  ASSERT_TRUE(phase.ok()) << phase.status();
  const double start = packing.density();
  const AttemptTotals totals =
      RunAttemptsChecked(*phase, packing, seed, attempts, 1, name, [&](const CheckedAttempt& a) {
        // Variable radii too: moved disks change radius, but an attempt never lowers the density.
        EXPECT_GE(packing.density(), a.density_before - 1e-12) << a.where;
        EXPECT_EQ(a.attempt.ejected, 0) << a.where;
      });
  EXPECT_GT(totals.applied, min_applied * attempts) << name;
  EXPECT_GT(totals.injected, 0) << name;
  EXPECT_GT(packing.density(), start);
}

TEST(NeighborRepellerInjectionTest, RejectsBadOptions) {
  Packing packing = Mps(Torus(), 0.05, 1);
  NeighborRepellerInjectionOptions options;
  options.max_new_disks = 0;
  EXPECT_EQ(NeighborRepellerInjection::Create(packing, options).status().code(),
            absl::StatusCode::kInvalidArgument);
  options = {};
  options.loose_preference = 0.5;
  EXPECT_EQ(NeighborRepellerInjection::Create(packing, options).status().code(),
            absl::StatusCode::kInvalidArgument);
}

// Paper section 5: neighbours go to the void corner of largest power distance from p, gaps are
// filled at the corner of largest weighted diameter; every state conflict-free and maximal.
TEST(NeighborRepellerInjectionTest, InvariantsWithVariableRadii) {
  for (const uint64_t seed : {41u, 42u}) {
    Packing packing = RadialTorusMps(seed);
    RunAndCheck(packing, seed, 400, "radial torus", 0.1);
    if (HasFatalFailure()) return;
  }
  const Domain domain = FromWktFile("l_shape_holes.wkt");
  auto linear = SizingFunction::Linear({0, 0}, 0.02, {0.01, 0}, 0.015, 0.03);
  ASSERT_TRUE(linear.ok()) << linear.status();
  auto bound = linear->BindTo(domain);
  ASSERT_TRUE(bound.ok()) << bound.status();
  auto packing = SampleMaximalPoissonDisks(domain, *bound, 7);
  ASSERT_TRUE(packing.ok()) << packing.status();
  RunAndCheck(*packing, 7, 400, "linear sizing, L with holes", 0.1);
}

TEST(NeighborRepellerInjectionTest, OutOfRangeDiskChangesNothing) {
  Packing packing = Mps(Torus(), 0.05, 2);
  auto phase = NeighborRepellerInjection::Create(packing);
  ASSERT_TRUE(phase.ok());
  TuningRng rng(1);
  const std::vector<Point2> centers = packing.centers();
  for (const int32_t p : {-1, static_cast<int32_t>(packing.size())}) {
    const PhaseAttempt a = phase->AttemptAt(packing, p, rng);
    EXPECT_FALSE(a.applied);
    EXPECT_EQ(a.changes(), 0);
  }
  EXPECT_EQ(packing.centers(), centers);
}

TEST(NeighborRepellerInjectionTest, InvariantsAfterEveryAttemptOnTorus) {
  for (const uint64_t seed : {1u, 2u, 3u}) {
    Packing packing = Mps(Torus(), 0.025, seed);
    TuningRng rng(seed);
    SaturatePhaseI(packing, rng);
    RunAndCheck(packing, seed, 600, "torus");
    if (HasFatalFailure()) return;
  }
}

TEST(NeighborRepellerInjectionTest, InvariantsAfterEveryAttemptFromMpsOnTorus) {
  Packing packing = Mps(Torus(), 0.02, 4);
  RunAndCheck(packing, 4, 800, "torus from MPS");
}

TEST(NeighborRepellerInjectionTest, InvariantsAfterEveryAttemptOnPolygonsWithHoles) {
  for (const char* name : {"l_shape_holes.wkt", "comb.wkt"}) {
    for (const uint64_t seed : {5u, 6u}) {
      Packing packing = Mps(FromWktFile(name), 0.02, seed);
      RunAndCheck(packing, seed, 500, name);
      if (HasFatalFailure()) return;
    }
  }
}

TEST(NeighborRepellerInjectionTest, DeterministicForASeed) {
  Packing a = Mps(Torus(), 0.025, 21);
  Packing b = Mps(Torus(), 0.025, 21);
  auto pa = NeighborRepellerInjection::Create(a);
  auto pb = NeighborRepellerInjection::Create(b);
  ASSERT_TRUE(pa.ok() && pb.ok());
  TuningRng ra(99), rb(99);
  for (int k = 0; k < 2000; ++k) {
    pa->Attempt(a, ra);
    pb->Attempt(b, rb);
  }
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.centers(), b.centers());
  EXPECT_GT(a.density(), 0.62);
}

// MPS, then phase I to its stall, then phase II alone to its stall: near 0.79 (paper Table 2).
TEST(NeighborRepellerInjectionTest, SaturatesNearPaperLevelAfterPhaseI) {
  for (const uint64_t seed : {1u, 2u}) {
    Packing packing = Mps(Torus(), 0.02, seed);
    TuningRng rng(seed);
    SaturatePhaseI(packing, rng);
    const double phase_one = packing.density();
    auto phase = NeighborRepellerInjection::Create(packing);
    ASSERT_TRUE(phase.ok());
    const auto t0 = std::chrono::steady_clock::now();
    int64_t attempts = 0;
    // Stall: a window of 2 N attempts injects fewer than max(1, N / 2000) disks.
    while (true) {
      const int64_t n0 = packing.size();
      for (int64_t k = 0; k < 2 * n0; ++k) phase->Attempt(packing, rng);
      attempts += 2 * n0;
      if (static_cast<double>(packing.size() - n0) < std::max(1.0, 0.0005 * n0)) break;
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("  seed %llu: phase I %.4f -> phase II %.4f, %lld attempts, %.2f s\n",
                static_cast<unsigned long long>(seed), phase_one, packing.density(),
                static_cast<long long>(attempts), seconds);
    EXPECT_GE(packing.density(), 0.77);
    ExpectValid(packing, "phase II saturated");
  }
}

TEST(NeighborRepellerInjectionTest, IsTheTunersSecondInjectionPhase) {
  Packing packing = Mps(Torus(), 0.025, 8);
  TuningOptions options;
  options.target_density = 0.8;
  options.phase = TuningPhase::kInjectNeighborRepeller;
  options.max_attempts = 3000;
  auto tuner = DensityTuner::Create(packing, options);
  ASSERT_TRUE(tuner.ok()) << tuner.status();
  const TuningResult result = tuner->RunToStop(packing, RunControl());
  EXPECT_EQ(result.progress.phase, TuningPhase::kInjectNeighborRepeller);
  EXPECT_GT(result.progress.injected, 100);
  ExpectValid(packing, "tuned by phase II");
}

}  // namespace
}  // namespace disktune

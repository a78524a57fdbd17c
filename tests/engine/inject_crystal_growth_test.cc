#include "server/engine/phases/inject_crystal_growth.h"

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
#include "server/engine/phases/inject_neighbor_repeller.h"
#include "server/engine/phases/inject_void_diameter.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"
#include "server/engine/tuning/density_tuner.h"
#include "tests/engine/packing_test_util.h"

namespace disktune {
namespace {

// Runs `phase` until a window of `window` N attempts injects fewer than max(1, N / 2000) net
// disks; returns the attempts made.
template <typename Phase>
int64_t Saturate(Phase& phase, Packing& packing, TuningRng& rng, double window) {
  int64_t attempts = 0;
  while (true) {
    const int64_t n0 = packing.size();
    const auto w = std::max<int64_t>(2000, static_cast<int64_t>(window * n0));
    for (int64_t k = 0; k < w; ++k) phase.Attempt(packing, rng);
    attempts += w;
    if (static_cast<double>(packing.size() - n0) < std::max(1.0, 0.0005 * n0)) return attempts;
  }
}

// Phase I then phase II to their stalls.
void SaturateTwoPhases(Packing& packing, TuningRng& rng) {
  auto one = VoidDiameterInjection::Create(packing);
  ASSERT_TRUE(one.ok());
  Saturate(*one, packing, rng, 1.0);
  auto two = NeighborRepellerInjection::Create(packing);
  ASSERT_TRUE(two.ok());
  Saturate(*two, packing, rng, 1.0);
}

// Every attempt: valid packing, exact bookkeeping, and frozen disks never move.
void RunAndCheck(Packing& packing, uint64_t seed, int attempts, const std::string& name) {
  auto phase = CrystalGrowthInjection::Create(packing);
  ASSERT_TRUE(phase.ok()) << phase.status();
  const double start = packing.density();
  const auto frozen_centers = [&] {
    std::vector<Point2> frozen;
    for (int32_t i = 0; i < packing.size(); ++i) {
      if (phase->IsFrozen(packing, i)) frozen.push_back(packing.center(i));
    }
    return frozen;
  };
  std::vector<Point2> frozen = frozen_centers();
  const AttemptTotals totals =
      RunAttemptsChecked(*phase, packing, seed, attempts, 1, name, [&](const CheckedAttempt& a) {
        // Every disk frozen before is still there and still frozen.
        const std::vector<Point2> still = frozen_centers();
        for (const Point2& f : frozen) {
          EXPECT_NE(std::find(still.begin(), still.end(), f), still.end())
              << a.where << ": a frozen disk moved";
        }
        frozen = still;
      });
  EXPECT_GT(totals.applied, attempts / 4) << name;
  EXPECT_GT(phase->FrozenCount(packing), attempts / 4) << name;
  EXPECT_GT(packing.density(), start) << name;
}

TEST(CrystalGrowthInjectionTest, RejectsBadOptionsAndVariableRadii) {
  Packing packing = Mps(Torus(), 0.05, 1);
  for (const auto& bad : {CrystalGrowthInjectionOptions{.max_new_disks = 0},
                          CrystalGrowthInjectionOptions{.void_injection_share = 1.0},
                          CrystalGrowthInjectionOptions{.attractor_pair_ratio = 2.5},
                          CrystalGrowthInjectionOptions{.max_stale_attractors = 0}}) {
    EXPECT_EQ(CrystalGrowthInjection::Create(packing, bad).status().code(),
              absl::StatusCode::kInvalidArgument);
  }
  const Domain domain = FromWktFile("l_shape_holes.wkt");
  auto linear = SizingFunction::Linear({0, 0}, 0.02, {0.01, 0}, 0.015, 0.03);
  ASSERT_TRUE(linear.ok()) << linear.status();
  auto bound = linear->BindTo(domain);
  ASSERT_TRUE(bound.ok()) << bound.status();
  EXPECT_EQ(CrystalGrowthInjection::Create(Packing(domain, *bound)).status().code(),
            absl::StatusCode::kFailedPrecondition);
}

TEST(CrystalGrowthInjectionTest, NucleusIsAPairRApartWithTwoAttractors) {
  Packing packing = Mps(Torus(), 0.05, 2);
  CrystalGrowthInjectionOptions options;
  auto phase = CrystalGrowthInjection::Create(packing, options);
  ASSERT_TRUE(phase.ok());
  TuningRng rng(3);
  phase->Attempt(packing, rng);  // no attractor yet: nucleates
  std::vector<Point2> frozen;
  for (int32_t i = 0; i < packing.size(); ++i) {
    if (phase->IsFrozen(packing, i)) frozen.push_back(packing.center(i));
  }
  ASSERT_EQ(frozen.size(), 2u);
  EXPECT_NEAR(std::sqrt(packing.domain().SquaredDistance(frozen[0], frozen[1])), 0.05, 1e-12);
  EXPECT_LE(phase->attractor_count(), 2u);
  EXPECT_GE(phase->attractor_count(), 1u);
  ExpectValid(packing, "nucleus");
}

TEST(CrystalGrowthInjectionTest, GrowsATriangularLattice) {
  // Without void-injection moves, every frozen disk froze at an attractor: r from two frozen
  // disks. After many attempts most frozen disks have six frozen neighbours exactly r away.
  Packing packing = Mps(Torus(), 0.025, 3);
  CrystalGrowthInjectionOptions options;
  options.void_injection_share = 0;
  auto phase = CrystalGrowthInjection::Create(packing, options);
  ASSERT_TRUE(phase.ok());
  TuningRng rng(4);
  for (int k = 0; k < 600; ++k) phase->Attempt(packing, rng);
  ExpectValid(packing, "lattice");
  int64_t frozen = 0, six = 0;
  for (int32_t i = 0; i < packing.size(); ++i) {
    if (!phase->IsFrozen(packing, i)) continue;
    ++frozen;
    int at_r = 0;
    packing.ForEachWithin(packing.center(i), 0.025 * (1 + 1e-6), [&](int32_t j, Vector2 d) {
      if (j != i && phase->IsFrozen(packing, j) &&
          std::abs(std::sqrt(SquaredLength(d)) - 0.025) < 1e-9)
        ++at_r;
    });
    six += at_r == 6 ? 1 : 0;
  }
  EXPECT_GT(frozen, 500);
  EXPECT_GT(six, frozen / 2) << six << " of " << frozen;
}

TEST(CrystalGrowthInjectionTest, InvariantsAfterEveryAttemptFromPhaseTwoOnTorus) {
  for (const uint64_t seed : {1u, 2u, 3u}) {
    Packing packing = Mps(Torus(), 0.025, seed);
    TuningRng rng(seed);
    SaturateTwoPhases(packing, rng);
    if (HasFatalFailure()) return;
    RunAndCheck(packing, seed, 700, "torus");
    if (HasFatalFailure()) return;
  }
}

TEST(CrystalGrowthInjectionTest, InvariantsAfterEveryAttemptFromMpsOnPolygons) {
  for (const char* name : {"l_shape_holes.wkt", "comb.wkt"}) {
    Packing packing = Mps(FromWktFile(name), 0.02, 7);
    RunAndCheck(packing, 7, 600, name);
    if (HasFatalFailure()) return;
  }
}

TEST(CrystalGrowthInjectionTest, SurvivesOtherPhasesChangingThePackingInBetween) {
  // Phase I swap-removes and moves disks between crystal attempts: frozen records go stale
  // without breaking anything.
  Packing packing = Mps(Torus(), 0.025, 9);
  auto crystal = CrystalGrowthInjection::Create(packing);
  auto one = VoidDiameterInjection::Create(packing);
  ASSERT_TRUE(crystal.ok() && one.ok());
  TuningRng rng(9);
  for (int k = 0; k < 400; ++k) {
    crystal->Attempt(packing, rng);
    one->Attempt(packing, rng);
    ExpectValid(packing, "interleaved attempt " + std::to_string(k));
    if (HasFatalFailure()) return;
  }
}

TEST(CrystalGrowthInjectionTest, DeterministicForASeed) {
  Packing a = Mps(Torus(), 0.025, 21);
  Packing b = Mps(Torus(), 0.025, 21);
  auto pa = CrystalGrowthInjection::Create(a);
  auto pb = CrystalGrowthInjection::Create(b);
  ASSERT_TRUE(pa.ok() && pb.ok());
  TuningRng ra(99), rb(99);
  for (int k = 0; k < 3000; ++k) {
    pa->Attempt(a, ra);
    pb->Attempt(b, rb);
  }
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.centers(), b.centers());
  EXPECT_GT(a.density(), 0.7);
}

// MPS, phase I and phase II to their stalls, then phase III alone: near 0.89 (paper Table 2).
TEST(CrystalGrowthInjectionTest, SaturatesNearPaperLevelAfterPhaseTwo) {
  for (const uint64_t seed : {1u, 2u}) {
    Packing packing = Mps(Torus(), 0.02, seed);
    TuningRng rng(seed);
    SaturateTwoPhases(packing, rng);
    if (HasFatalFailure()) return;
    const double phase_two = packing.density();
    auto phase = CrystalGrowthInjection::Create(packing);
    ASSERT_TRUE(phase.ok());
    const auto t0 = std::chrono::steady_clock::now();
    const int64_t attempts = Saturate(*phase, packing, rng, 1.0);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf(
        "  seed %llu: phase II %.4f -> phase III %.4f, %lld attempts, %.2f s, %lld frozen\n",
        static_cast<unsigned long long>(seed), phase_two, packing.density(),
        static_cast<long long>(attempts), seconds,
        static_cast<long long>(phase->FrozenCount(packing)));
    EXPECT_GE(packing.density(), 0.86);
    ExpectValid(packing, "phase III saturated");
  }
}

// The auto policy (no named phase) runs I, II, III by measured stall and reaches 0.85.
TEST(CrystalGrowthInjectionTest, AutoTunerReachesPointEightFive) {
  for (const uint64_t seed : {1u, 2u}) {
    Packing packing = Mps(Torus(), 0.02, seed);
    TuningOptions options;
    options.target_density = 0.85;
    options.seed = seed;
    auto tuner = DensityTuner::Create(packing, options);
    ASSERT_TRUE(tuner.ok()) << tuner.status();
    const TuningResult result = tuner->RunToStop(packing, RunControl());
    std::printf(
        "  seed %llu: %s at %.4f after %lld attempts, phase %s, %.2f s\n",
        static_cast<unsigned long long>(seed), std::string(TuningStopName(result.stop)).c_str(),
        packing.density(), static_cast<long long>(result.progress.attempts),
        std::string(PhaseName(result.progress.phase)).c_str(), result.progress.elapsed_seconds);
    EXPECT_EQ(result.stop, TuningStop::kTargetReached);
    EXPECT_LE(std::abs(packing.density() - 0.85), tuner->tolerance());
    ExpectValid(packing, "auto tuned");
  }
}

}  // namespace
}  // namespace disktune

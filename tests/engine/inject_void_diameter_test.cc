#include "server/engine/phases/inject_void_diameter.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "server/engine/domain/sizing_function.h"
#include "server/engine/packing/packing_verifier.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"
#include "tests/engine/packing_test_util.h"

namespace disktune {
namespace {

Packing MakePacking(const Domain& domain, double r, const std::vector<Point2>& centers) {
  Packing packing(domain, *SizingFunction::Uniform(r)->BindTo(domain));
  for (const Point2& c : centers) packing.Add(c);
  return packing;
}

// Runs `attempts` attempts, verifying after every `verify_every` and checking the bookkeeping
// (disk count, monotone density) after each one.
void RunAndCheck(Packing& packing, uint64_t seed, int attempts, int verify_every,
                 const std::string& name) {
  auto phase = VoidDiameterInjection::Create(packing);
  ASSERT_TRUE(phase.ok()) << phase.status();
  const AttemptTotals totals = RunAttemptsChecked(
      *phase, packing, seed, attempts, verify_every, name, [&](const CheckedAttempt& a) {
        EXPECT_EQ(a.attempt.ejected, 0) << a.where;
        EXPECT_GE(packing.density(), a.density_before) << a.where;
      });
  // Uniform radii: most attempts at least move a disk; variable radii keep only injections.
  if (packing.sizing().uniform()) {
    EXPECT_GT(totals.applied, attempts / 2) << name;
  }
  EXPECT_GT(totals.injected, attempts / 20) << name;
}

TEST(VoidDiameterInjectionTest, ReplacesAHexRingHoleByDisksAtDiameterCorners) {
  // The removed disk's void (corners at 0.638 r) is wider than r: more than one new disk.
  const Domain domain = Torus();
  const double r = 0.05;
  const Point2 p{0.5, 0.5};
  std::vector<Point2> centers{p};
  for (int k = 0; k < 6; ++k) {
    const double t = k * std::numbers::pi / 3;
    centers.push_back({p.x + 1.5 * r * std::cos(t), p.y + 1.5 * r * std::sin(t)});
  }
  Packing packing = MakePacking(domain, r, centers);
  auto phase = VoidDiameterInjection::Create(packing);
  ASSERT_TRUE(phase.ok());
  TuningRng rng(1);
  const PhaseAttempt a = phase->AttemptAt(packing, 0, rng);
  EXPECT_TRUE(a.applied);
  EXPECT_EQ(a.moved, 1);
  EXPECT_GE(a.injected, 1);
  EXPECT_EQ(packing.size(), 7 + a.injected);
  // The new disks sit r from two ring disks each (void corners) or r from a new disk, never
  // closer than r to any disk, and together cover the hole: every point within 0.7 r of p.
  for (int i = 0; i < packing.size(); ++i) {
    for (int j = i + 1; j < packing.size(); ++j) {
      EXPECT_GE(Distance(packing.center(i), packing.center(j)), r * (1 - kEps));
    }
  }
  for (int k = 0; k < 72; ++k) {
    const double t = k * std::numbers::pi / 36;
    for (const double s : {0.0, 0.3, 0.64}) {
      EXPECT_TRUE(packing.Covers({p.x + s * r * std::cos(t), p.y + s * r * std::sin(t)}));
    }
  }
}

TEST(VoidDiameterInjectionTest, HexLatticeHoleOnlyMovesTheDisk) {
  const Domain domain = Torus();
  const double r = 0.05;
  const Point2 p{0.5, 0.5};
  std::vector<Point2> centers{p};
  for (int k = 0; k < 6; ++k) {
    const double t = k * std::numbers::pi / 3;
    centers.push_back({p.x + r * std::cos(t), p.y + r * std::sin(t)});
  }
  Packing packing = MakePacking(domain, r, centers);
  auto phase = VoidDiameterInjection::Create(packing);
  ASSERT_TRUE(phase.ok());
  TuningRng rng(1);
  const PhaseAttempt a = phase->AttemptAt(packing, 0, rng);
  EXPECT_EQ(a.injected, 0);
  EXPECT_EQ(packing.size(), 7);
  // The void is the single point p: the disk goes back there.
  EXPECT_NEAR(packing.center(0).x, p.x, 1e-12);
  EXPECT_NEAR(packing.center(0).y, p.y, 1e-12);
}

TEST(VoidDiameterInjectionTest, InvariantsAfterEveryAttemptOnTorus) {
  for (const uint64_t seed : {1u, 2u, 3u}) {
    Packing packing = Mps(Torus(), 0.025, seed);
    ASSERT_LT(packing.size(), 1300);
    RunAndCheck(packing, seed, 1200, 1, "torus");
    if (::testing::Test::HasFatalFailure()) return;
  }
}

TEST(VoidDiameterInjectionTest, InvariantsAfterEveryAttemptOnPolygonsWithHolesAndSharpCorners) {
  for (const char* name : {"l_shape_holes.wkt", "comb.wkt"}) {
    for (const uint64_t seed : {4u, 5u}) {
      Packing packing = Mps(FromWktFile(name), 0.02, seed);
      RunAndCheck(packing, seed, 800, 1, name);
      if (::testing::Test::HasFatalFailure()) return;
    }
  }
}

TEST(VoidDiameterInjectionTest, InvariantsOnALargerPackingEveryHundredAttempts) {
  Packing packing = Mps(Torus(), 0.005, 11);
  ASSERT_GT(packing.size(), 25000);
  RunAndCheck(packing, 11, 5000, 100, "torus r=0.005");
}

TEST(VoidDiameterInjectionTest, DeterministicForASeed) {
  Packing a = Mps(Torus(), 0.02, 21);
  Packing b = Mps(Torus(), 0.02, 21);
  auto pa = VoidDiameterInjection::Create(a);
  auto pb = VoidDiameterInjection::Create(b);
  ASSERT_TRUE(pa.ok() && pb.ok());
  TuningRng ra(99), rb(99);
  for (int k = 0; k < 3000; ++k) {
    pa->Attempt(a, ra);
    pb->Attempt(b, rb);
  }
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.centers(), b.centers());
  EXPECT_GT(a.density(), 0.6);
}

// Phase I alone from MPS on the unit torus, r = 0.01, saturates near 0.75 (paper Table 2).
TEST(VoidDiameterInjectionTest, SaturatesNearPaperLevelOnUnitTorus) {
  Packing packing = Mps(Torus(), 0.01, 31);
  auto phase = VoidDiameterInjection::Create(packing);
  ASSERT_TRUE(phase.ok());
  TuningRng rng(31);
  const double start = packing.density();
  const int64_t n0 = packing.size();
  const int64_t attempts = 30 * n0;
  for (int64_t k = 0; k < attempts; ++k) {
    phase->Attempt(packing, rng);
    if ((k + 1) % (10 * n0) == 0) {
      std::printf("  attempts %lld (%.0f per disk): density %.4f, disks %lld\n",
                  static_cast<long long>(k + 1), static_cast<double>(k + 1) / n0, packing.density(),
                  static_cast<long long>(packing.size()));
      ExpectValid(packing, "saturation run");
      if (::testing::Test::HasFatalFailure()) return;
    }
  }
  std::printf("  phase I injection: %.4f -> %.4f after %lld attempts\n", start, packing.density(),
              static_cast<long long>(attempts));
  EXPECT_GE(packing.density(), 0.72);
}

}  // namespace
}  // namespace disktune

namespace disktune {
namespace {

// Variable radii (paper section 5): weighted-diameter corners, same invariants.
TEST(VoidDiameterInjectionTest, InvariantsWithVariableRadii) {
  Packing packing = RadialTorusMps(41);
  RunAndCheck(packing, 41, 800, 1, "radial sizing");
}

}  // namespace
}  // namespace disktune

#include "server/engine/phases/eject_void_diameter.h"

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
  auto phase = VoidDiameterEjection::Create(packing);
  ASSERT_TRUE(phase.ok()) << phase.status();
  const AttemptTotals totals = RunAttemptsChecked(
      *phase, packing, seed, attempts, verify_every, name, [&](const CheckedAttempt& a) {
        EXPECT_EQ(a.attempt.injected, 0) << a.where;
        EXPECT_EQ(a.attempt.ejected, a.attempt.applied ? 1 : 0) << a.where;
        EXPECT_EQ(a.attempt.moved, a.attempt.applied ? 1 : 0) << a.where;
        EXPECT_LE(packing.density(), a.density_before) << a.where;
      });
  EXPECT_GT(totals.applied, attempts / 50) << name;
}

TEST(DiskIntersectionBoxTest, ExactBoxesOfLensesAndEmptyIntersections) {
  Box2 box;
  // One disk: its own box.
  ASSERT_TRUE(DiskIntersectionBox({{1, 2}}, 0.5, &box));
  EXPECT_DOUBLE_EQ(box.lo.x, 0.5);
  EXPECT_DOUBLE_EQ(box.hi.y, 2.5);
  // Two unit disks 1 apart on the x axis: the lens spans x in [0, 1] and |y| <= sqrt(3)/2.
  ASSERT_TRUE(DiskIntersectionBox({{0, 0}, {1, 0}}, 1, &box));
  EXPECT_NEAR(box.lo.x, 0, 1e-15);
  EXPECT_NEAR(box.hi.x, 1, 1e-15);
  EXPECT_NEAR(box.lo.y, -std::sqrt(3.0) / 2, 1e-15);
  EXPECT_NEAR(box.hi.y, std::sqrt(3.0) / 2, 1e-15);
  // Three disks around a point that only the first two share.
  EXPECT_FALSE(DiskIntersectionBox({{0, 0}, {1.9, 0}, {0.95, 3}}, 1, &box));
  EXPECT_FALSE(DiskIntersectionBox({{0, 0}, {2.5, 0}}, 1, &box));
}

TEST(VoidDiameterEjectionTest, ReplacesTwoDisksOfASparseRingByOne) {
  // Two disks 0.5 r apart inside a ring of neighbours 1.6 r from their midpoint: their joint void
  // is small enough for one disk, which lands where it covers every corner.
  const Domain domain = Torus();
  const double r = 0.05;
  const Point2 m{0.5, 0.5};
  std::vector<Point2> centers{{m.x - 0.25 * r, m.y}, {m.x + 0.25 * r, m.y}};
  for (int k = 0; k < 6; ++k) {
    const double t = k * std::numbers::pi / 3;
    centers.push_back({m.x + 1.6 * r * std::cos(t), m.y + 1.6 * r * std::sin(t)});
  }
  Packing packing = MakePacking(domain, r, centers);
  auto phase = VoidDiameterEjection::Create(packing);
  ASSERT_TRUE(phase.ok());
  TuningRng rng(3);
  const PhaseAttempt a = phase->AttemptOn(packing, 0, 1, rng);
  ASSERT_TRUE(a.applied);
  EXPECT_EQ(packing.size(), 7);
  for (int k = 0; k < 72; ++k) {
    const double t = k * std::numbers::pi / 36;
    for (const double s : {0.0, 0.3, 0.6}) {
      EXPECT_TRUE(packing.Covers({m.x + s * r * std::cos(t), m.y + s * r * std::sin(t)}));
    }
  }
}

TEST(VoidDiameterEjectionTest, RefusesWhenNoSingleDiskCoversThePairsVoid) {
  // A hexagonal ring of radius 1.5 r around two disks r apart: the joint void is wider than 2 r.
  const Domain domain = Torus();
  const double r = 0.05;
  std::vector<Point2> centers{{0.5 - 0.5 * r, 0.5}, {0.5 + 0.5 * r, 0.5}};
  for (int k = 0; k < 8; ++k) {
    const double t = k * std::numbers::pi / 4;
    centers.push_back({0.5 + 1.9 * r * std::cos(t), 0.5 + 1.9 * r * std::sin(t)});
  }
  Packing packing = MakePacking(domain, r, centers);
  const std::vector<Point2> before = packing.centers();
  auto phase = VoidDiameterEjection::Create(packing);
  ASSERT_TRUE(phase.ok());
  TuningRng rng(3);
  const PhaseAttempt a = phase->AttemptOn(packing, 0, 1, rng);
  EXPECT_FALSE(a.applied);
  EXPECT_EQ(a.changes(), 0);
  EXPECT_EQ(packing.centers(), before);
}

TEST(VoidDiameterEjectionTest, InvariantsAfterEveryAttemptOnTorus) {
  for (const uint64_t seed : {1u, 2u, 3u}) {
    Packing packing = Mps(Torus(), 0.025, seed);
    ASSERT_LT(packing.size(), 1300);
    RunAndCheck(packing, seed, 1200, 1, "torus");
    if (HasFatalFailure()) return;
  }
}

TEST(VoidDiameterEjectionTest, InvariantsAfterEveryAttemptOnPolygonsWithHolesAndSharpCorners) {
  for (const char* name : {"l_shape_holes.wkt", "comb.wkt"}) {
    for (const uint64_t seed : {4u, 5u}) {
      Packing packing = Mps(FromWktFile(name), 0.02, seed);
      RunAndCheck(packing, seed, 800, 1, name);
      if (HasFatalFailure()) return;
    }
  }
}

TEST(VoidDiameterEjectionTest, InvariantsOnALargerPackingEveryHundredAttempts) {
  Packing packing = Mps(Torus(), 0.005, 11);
  ASSERT_GT(packing.size(), 25000);
  RunAndCheck(packing, 11, 5000, 100, "torus r=0.005");
}

TEST(VoidDiameterEjectionTest, DeterministicForASeed) {
  Packing a = Mps(Torus(), 0.02, 21);
  Packing b = Mps(Torus(), 0.02, 21);
  auto pa = VoidDiameterEjection::Create(a);
  auto pb = VoidDiameterEjection::Create(b);
  ASSERT_TRUE(pa.ok() && pb.ok());
  TuningRng ra(99), rb(99);
  const double start = a.density();
  for (int k = 0; k < 3000; ++k) {
    pa->Attempt(a, ra);
    pb->Attempt(b, rb);
  }
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.centers(), b.centers());
  EXPECT_LT(a.density(), start - 0.02);
}

// Phase I alone from MPS on the unit torus, r = 0.01, saturates near 0.41 (paper Table 2).
TEST(VoidDiameterEjectionTest, SaturatesNearPaperLevelOnUnitTorus) {
  Packing packing = Mps(Torus(), 0.01, 31);
  auto phase = VoidDiameterEjection::Create(packing);
  ASSERT_TRUE(phase.ok());
  TuningRng rng(31);
  const double start = packing.density();
  const int64_t n0 = packing.size();
  const int64_t attempts = 20 * n0;
  for (int64_t k = 0; k < attempts; ++k) {
    phase->Attempt(packing, rng);
    if ((k + 1) % (5 * n0) == 0) {
      std::printf("  attempts %lld (%.0f per initial disk): density %.4f, disks %lld\n",
                  static_cast<long long>(k + 1), static_cast<double>(k + 1) / n0, packing.density(),
                  static_cast<long long>(packing.size()));
      ExpectValid(packing, "saturation run");
      if (HasFatalFailure()) return;
    }
  }
  std::printf("  phase I ejection: %.4f -> %.4f after %lld attempts\n", start, packing.density(),
              static_cast<long long>(attempts));
  EXPECT_LE(packing.density(), 0.44);
}

}  // namespace
}  // namespace disktune

namespace disktune {
namespace {

// Variable radii: the partial void left by the new disk is checked as well.
TEST(VoidDiameterEjectionTest, InvariantsWithVariableRadii) {
  Packing packing = RadialTorusMps(41);
  RunAndCheck(packing, 41, 800, 1, "radial sizing");
}

}  // namespace
}  // namespace disktune

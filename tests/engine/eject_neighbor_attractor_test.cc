#include "server/engine/phases/eject_neighbor_attractor.h"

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
#include "server/engine/tuning/density_tuner.h"
#include "server/engine/tuning/tuning_phase.h"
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

TEST(MinimumEnclosingCircleTest, ExactCircles) {
  // Acute triangle (0,0), (2,0), (1,1.5): its circumcircle, centre (1, 0.41666...), radius
  // 1.08333...
  const std::vector<Point2> acute{{0, 0}, {2, 0}, {1, 1.5}};
  const Circle a = MinimumEnclosingCircle(acute);
  EXPECT_NEAR(a.center.x, 1, 1e-15);
  EXPECT_NEAR(a.center.y, 1.25 / 3, 1e-15);
  EXPECT_NEAR(a.radius, 1.5 - 1.25 / 3, 1e-15);
  // Obtuse triangle and interior points: the circle on the longest side.
  const std::vector<Point2> obtuse{{0, 0}, {4, 0}, {2, 0.5}, {1, 0.2}, {3, -0.3}};
  const Circle o = MinimumEnclosingCircle(obtuse);
  EXPECT_DOUBLE_EQ(o.center.x, 2);
  EXPECT_DOUBLE_EQ(o.center.y, 0);
  EXPECT_DOUBLE_EQ(o.radius, 2);
  // One point; collinear points.
  const std::vector<Point2> one{{3, 4}};
  EXPECT_EQ(MinimumEnclosingCircle(one).radius, 0);
  const std::vector<Point2> line{{0, 0}, {1, 1}, {3, 3}, {2, 2}};
  const Circle l = MinimumEnclosingCircle(line);
  EXPECT_NEAR(l.center.x, 1.5, 1e-15);
  EXPECT_NEAR(l.radius, 1.5 * std::sqrt(2.0), 1e-14);
  // A regular hexagon's vertices: its circumcircle.
  std::vector<Point2> hex;
  for (int k = 0; k < 6; ++k) {
    const double t = k * std::numbers::pi / 3;
    hex.push_back({5 + 2 * std::cos(t), 1 + 2 * std::sin(t)});
  }
  const Circle h = MinimumEnclosingCircle(hex);
  EXPECT_NEAR(h.center.x, 5, 1e-14);
  EXPECT_NEAR(h.center.y, 1, 1e-14);
  EXPECT_NEAR(h.radius, 2, 1e-14);
}

// The q' construction: on segment pq, strictly closer to p, and with q there the packing is still
// maximal, its only conflict (if any) being with p.
TEST(NeighborAttractorEjectionTest, AttractedNeighbourComesCloserAndCoversItsVoid) {
  Packing packing = Mps(Torus(), 0.025, 7);
  auto phase = NeighborAttractorEjection::Create(packing);
  ASSERT_TRUE(phase.ok()) << phase.status();
  const Domain& domain = packing.domain();
  int moved = 0, into_p = 0;
  for (int32_t p = 0; p < 150; ++p) {
    const double r = packing.radius(p);
    std::vector<int32_t> neighbours;
    packing.ForEachWithin(packing.center(p), 2 * r, [&](int32_t j, Vector2 d) {
      if (j != p && SquaredLength(d) < 4 * r * r) neighbours.push_back(j);
    });
    for (const int32_t q : neighbours) {
      Point2 target;
      if (!phase->AttractedPosition(packing, p, q, nullptr, &target)) continue;
      ++moved;
      const Vector2 pq = domain.Displacement(packing.center(p), packing.center(q));
      const Vector2 pt = domain.Displacement(packing.center(p), target);
      EXPECT_LT(SquaredLength(pt), SquaredLength(pq));
      EXPECT_NEAR(Cross(pq, pt), 0, 1e-15);
      EXPECT_GT(Dot(pq, pt), 0);
      const Point2 old = packing.center(q);
      packing.Move(q, target);
      const auto stats = VerifyPacking(packing);
      ASSERT_TRUE(stats.ok());
      EXPECT_TRUE(stats->maximal) << "gap " << stats->max_gap_ratio;
      if (!stats->conflict_free) {
        ++into_p;
        EXPECT_EQ(stats->conflict_count, 1);
        EXPECT_LT(domain.SquaredDistance(target, packing.center(p)), r * r);
      }
      packing.Move(q, old);
      break;
    }
    if (HasFatalFailure()) return;
  }
  EXPECT_GT(moved, 100);
  EXPECT_GT(into_p, 0);  // the attraction does reach into p's disk
}

void RunAndCheck(Packing& packing, uint64_t seed, int attempts, int verify_every,
                 const std::string& name) {
  auto phase = NeighborAttractorEjection::Create(packing);
  ASSERT_TRUE(phase.ok()) << phase.status();
  const AttemptTotals totals = RunAttemptsChecked(
      *phase, packing, seed, attempts, verify_every, name, [&](const CheckedAttempt& a) {
        EXPECT_EQ(a.attempt.injected, 0) << a.where;
        EXPECT_LE(a.attempt.ejected, 1) << a.where;
        EXPECT_EQ(a.attempt.applied, a.attempt.changes() > 0) << a.where;
      });
  EXPECT_GT(totals.ejected, attempts / 40) << name;
}

TEST(NeighborAttractorEjectionTest, InvariantsAfterEveryAttemptOnTorus) {
  for (const uint64_t seed : {1u, 2u, 3u}) {
    Packing packing = Mps(Torus(), 0.025, seed);
    ASSERT_LT(packing.size(), 1300);
    RunAndCheck(packing, seed, 1200, 1, "torus");
    if (HasFatalFailure()) return;
  }
}

TEST(NeighborAttractorEjectionTest, InvariantsAfterEveryAttemptFromPhaseOneSaturation) {
  for (const uint64_t seed : {4u, 5u}) {
    Packing packing = Mps(Torus(), 0.02, seed);
    RunPhaseToStall(packing, TuningPhase::kEjectVoidDiameter, seed);
    ASSERT_LT(packing.density(), 0.46);
    RunAndCheck(packing, seed, 2000, 1, "torus after phase I");
    if (HasFatalFailure()) return;
  }
}

TEST(NeighborAttractorEjectionTest, InvariantsAfterEveryAttemptOnPolygonsWithHoles) {
  for (const char* name : {"l_shape_holes.wkt", "comb.wkt"}) {
    for (const uint64_t seed : {4u, 5u}) {
      Packing packing = Mps(FromWktFile(name), 0.02, seed);
      RunAndCheck(packing, seed, 800, 1, name);
      if (HasFatalFailure()) return;
    }
  }
}

TEST(NeighborAttractorEjectionTest, InvariantsWithVariableRadii) {
  Packing packing = RadialTorusMps(41);
  const double start = packing.density();
  RunAndCheck(packing, 41, 800, 1, "radial sizing");
  EXPECT_LT(packing.density(), start);
}

// A regression: when the last neighbours could not move, p was relocated to cover the last one's
// void instead of its own, and left a gap (found by the tiled runs' test: this sizing, seed 4, a
// gap after 14805 attempts).
TEST(NeighborAttractorEjectionTest, InvariantsWithVariableRadiiInAPolygon) {
  const Domain domain = FromWktFile("l_shape_holes.wkt");
  const SizingFunction sizing =
      *SizingFunction::Radial({0.5, 0.5}, 0.0028, 0.004, 0.0028, 0.0038)->BindTo(domain);
  Packing packing = *SampleMaximalPoissonDisks(domain, sizing, 4);
  auto injection = MakePhaseOperation(TuningPhase::kInjectVoidDiameter, packing);
  auto attractor = NeighborAttractorEjection::Create(packing);
  ASSERT_TRUE(injection.ok() && attractor.ok());
  TuningRng rng(4);
  for (int k = 0; k < 30000; ++k) (*injection)->Attempt(packing, rng);
  const double start = packing.density();
  for (int k = 0; k < 20000; ++k) {
    attractor->Attempt(packing, rng);
    if (k % 1000 == 999) ExpectValid(packing, "attempt " + std::to_string(k));
    if (HasFatalFailure()) return;
  }
  EXPECT_LT(packing.density(), start - 0.05);
}

TEST(NeighborAttractorEjectionTest, DeterministicForASeed) {
  Packing a = Mps(Torus(), 0.02, 21);
  Packing b = Mps(Torus(), 0.02, 21);
  auto pa = NeighborAttractorEjection::Create(a);
  auto pb = NeighborAttractorEjection::Create(b);
  ASSERT_TRUE(pa.ok() && pb.ok());
  TuningRng ra(99), rb(99);
  const double start = a.density();
  for (int k = 0; k < 3000; ++k) {
    pa->Attempt(a, ra);
    pb->Attempt(b, rb);
  }
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.centers(), b.centers());
  EXPECT_LT(a.density(), start - 0.05);
}

// From MPS, phase I to its measured stall, then phase II alone to its stall: near 0.35 (paper
// Table 2), on the unit torus with r = 0.01.
TEST(NeighborAttractorEjectionTest, SaturatesNearPaperLevelAfterPhaseOne) {
  Packing packing = Mps(Torus(), 0.01, 31);
  const double mps = packing.density();
  const auto t0 = std::chrono::steady_clock::now();
  const TuningResult one = RunPhaseToStall(packing, TuningPhase::kEjectVoidDiameter, 31);
  const double after_one = packing.density();
  const auto t1 = std::chrono::steady_clock::now();
  const TuningResult two = RunPhaseToStall(packing, TuningPhase::kEjectNeighborAttractor, 32);
  const auto t2 = std::chrono::steady_clock::now();
  std::printf(
      "  MPS %.4f -> phase I %.4f (%lld attempts, %.2f s) -> phase II %.4f (%lld attempts, "
      "%lld applied, %.2f s), %lld disks\n",
      mps, after_one, static_cast<long long>(one.progress.attempts),
      std::chrono::duration<double>(t1 - t0).count(), packing.density(),
      static_cast<long long>(two.progress.attempts), static_cast<long long>(two.progress.applied),
      std::chrono::duration<double>(t2 - t1).count(), static_cast<long long>(packing.size()));
  EXPECT_EQ(two.stop, TuningStop::kSaturated);
  EXPECT_LE(packing.density(), 0.37);
  ExpectValid(packing, "phase II saturation");
}

// The automatic policy (phase I, then II on a measured stall) reaches 0.36, below phase I's
// saturation, on an r = 0.02 torus (0.35 needs phase III there: eject_crystal_growth_test).
TEST(NeighborAttractorEjectionTest, AutoTunerReaches036) {
  for (const uint64_t seed : {1u, 2u}) {
    Packing packing = Mps(Torus(), 0.02, seed);
    TuningOptions options;
    options.target_density = 0.36;
    options.seed = seed;
    auto tuner = DensityTuner::Create(packing, options);
    ASSERT_TRUE(tuner.ok()) << tuner.status();
    const TuningResult result = tuner->RunToStop(packing, RunControl());
    EXPECT_EQ(result.stop, TuningStop::kTargetReached)
        << TuningStopName(result.stop) << " at " << packing.density();
    EXPECT_LE(std::abs(packing.density() - 0.36), tuner->tolerance()) << packing.density();
    ExpectValid(packing, "auto tuner 0.36");
  }
}

}  // namespace
}  // namespace disktune

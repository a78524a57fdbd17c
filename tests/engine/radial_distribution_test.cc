// g(r): exact delta peaks of lattices (against the lattice's own shells), the ideal-gas
// normalisation, MPS's exclusion zone and its approach to 1, the polygon border estimator, and
// bad input.
#include "server/engine/analysis/radial_distribution.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <numbers>
#include <random>

#include "tests/engine/packing_test_util.h"

namespace disktune {
namespace {

Packing EmptyTorusPacking(double r) {
  const Domain domain = Torus();
  return Packing(domain, *SizingFunction::Uniform(r)->BindTo(domain));
}

// The lattice {u e1 + v e2} on the unit torus, `columns` x `rows` points.
Packing LatticePacking(Vector2 e1, Vector2 e2, int columns, int rows) {
  Packing packing = EmptyTorusPacking(0.01);
  for (int v = 0; v < rows; ++v) {
    for (int u = 0; u < columns; ++u) {
      packing.Add(packing.domain().Wrap(Point2{0.01, 0.02} + (u * e1 + v * e2)));
    }
  }
  return packing;
}

// g of a lattice from its shells: around every point, one neighbour per lattice vector shorter
// than the reach, all N points alike.
std::vector<double> LatticeG(Vector2 e1, Vector2 e2, int64_t n,
                             const RadialDistributionOptions& o) {
  const double d_hex = std::sqrt(2.0 / (std::sqrt(3.0) * static_cast<double>(n)));
  const double width = o.max_distance * d_hex / o.bins;
  std::vector<double> count(o.bins, 0);
  for (int u = -60; u <= 60; ++u) {
    for (int v = -60; v <= 60; ++v) {
      if (u == 0 && v == 0) continue;
      const double t = Length(u * e1 + v * e2) / width;
      if (t >= o.bins) continue;
      // Away from a bin edge, so the bin is not a matter of rounding.
      EXPECT_GT(t - std::floor(t), 1e-6);
      EXPECT_LT(t - std::floor(t), 1 - 1e-6);
      count[static_cast<int>(t)] += 1;
    }
  }
  std::vector<double> g(o.bins);
  for (int k = 0; k < o.bins; ++k) {
    const double lo = k * width, hi = (k + 1) * width;
    g[k] = count[k] * n / (n * (n - 1.0) * std::numbers::pi * (hi * hi - lo * lo));
  }
  return g;
}

void ExpectLatticeG(Vector2 e1, Vector2 e2, int columns, int rows, double nearest) {
  const Packing packing = LatticePacking(e1, e2, columns, rows);
  const RadialDistributionOptions options;
  auto g = ComputeRadialDistribution(packing, options);
  ASSERT_TRUE(g.ok()) << g.status();
  const std::vector<double> expected = LatticeG(e1, e2, packing.size(), options);
  ASSERT_EQ(g->value.size(), 100u);
  EXPECT_EQ(g->reference_count, packing.size());
  const double d_hex = HexagonalSpacing(1.0, packing.size());
  EXPECT_DOUBLE_EQ(g->hex_spacing, d_hex);
  int peaks = 0;
  for (int k = 0; k < options.bins; ++k) {
    EXPECT_NEAR(g->value[k], expected[k], 1e-9 * (1 + expected[k])) << "bin " << k;
    EXPECT_DOUBLE_EQ(g->distance[k], (k + 0.5) * 0.04);
    // Zero below the nearest-neighbour distance, and everywhere between the shells.
    if ((k + 1) * 0.04 * d_hex < nearest) {
      EXPECT_EQ(g->value[k], 0) << "bin " << k;
    }
    if (expected[k] == 0) {
      EXPECT_EQ(g->value[k], 0) << "bin " << k;
    }
    if (g->value[k] > 0) ++peaks;
  }
  EXPECT_GE(peaks, 5);
  EXPECT_LE(peaks, 40);
}

TEST(RadialDistributionTest, SquareLatticeHasDeltaPeaksAtItsShells) {
  // 10 x 10, spacing 0.1: shells 0.1 (4), 0.1 sqrt 2 (4), 0.2 (4), 0.1 sqrt 5 (8), ...
  ExpectLatticeG({0.1, 0}, {0, 0.1}, 10, 10, 0.1);
  const Packing packing = LatticePacking({0.1, 0}, {0, 0.1}, 10, 10);
  auto g = ComputeRadialDistribution(packing);
  ASSERT_TRUE(g.ok());
  // The first shell by hand: 4 neighbours in bin floor(0.1 / (0.04 d_hex)).
  const double d_hex = HexagonalSpacing(1.0, 100);
  const int k = static_cast<int>(0.1 / (0.04 * d_hex));
  const double lo = k * 0.04 * d_hex, hi = (k + 1) * 0.04 * d_hex;
  EXPECT_NEAR(g->value[k], 4.0 / (99.0 * std::numbers::pi * (hi * hi - lo * lo)), 1e-9);
}

TEST(RadialDistributionTest, TriangularLatticeHasDeltaPeaksAtItsShells) {
  // 26 columns 1/26 apart, 30 rows 1/30 apart, odd rows shifted by half a column: within 0.1% of
  // equilateral, periodic; nearest neighbours at 1/26 (2) and sqrt(1/52^2 + 1/30^2) (4).
  ExpectLatticeG({1.0 / 26, 0}, {1.0 / 52, 1.0 / 30}, 26, 30, 1.0 / 26);
}

TEST(RadialDistributionTest, IdealGasGivesOne) {
  Packing packing = EmptyTorusPacking(0.01);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 20000; ++i) packing.Add({u(rng), u(rng)});
  RadialDistributionOptions options;
  options.bins = 10;
  auto g = ComputeRadialDistribution(packing, options);
  ASSERT_TRUE(g.ok());
  // Bin k holds about 20000 * 20000 / 1 * pi (r+^2 - r-^2) pairs: thousands, so within a few %.
  for (int k = 1; k < 10; ++k) EXPECT_NEAR(g->value[k], 1.0, 0.06) << "bin " << k;
}

TEST(RadialDistributionTest, MpsIsZeroInsideTheConflictDistanceAndTendsToOne) {
  constexpr double kR = 0.01;
  const Packing packing = Mps(Torus(), kR, 11);
  auto g = ComputeRadialDistribution(packing);
  ASSERT_TRUE(g.ok()) << g.status();
  const double d_hex = g->hex_spacing;
  // Conflict-free: |p_i - p_j| >= r (1 - eps), so nothing below r / d_hex (about 0.78).
  const double width = 0.04;
  double far_sum = 0;
  int far_count = 0, first_above = -1;
  for (int k = 0; k < 100; ++k) {
    if ((k + 1) * width * d_hex < kR * (1 - 1e-9)) {
      EXPECT_EQ(g->value[k], 0) << "bin " << k;
    }
    if (first_above < 0 && k * width * d_hex >= kR) first_above = k;
    if (g->distance[k] >= 3) {
      far_sum += g->value[k];
      ++far_count;
    }
  }
  ASSERT_GE(first_above, 1);
  // Just past the exclusion distance lies MPS's first (and highest) peak.
  EXPECT_GT(g->value[first_above], 1.3);
  EXPECT_NEAR(far_sum / far_count, 1.0, 0.05);
}

TEST(RadialDistributionTest, PolygonUsesTheInnerDisksOnly) {
  const Domain square = *Domain::FromWkt("POLYGON ((0 0, 1 0, 1 1, 0 1, 0 0))");
  constexpr double kR = 0.01;
  const Packing packing = Mps(square, kR, 4);
  RadialDistributionOptions options;
  options.max_distance = 3;
  auto g = ComputeRadialDistribution(packing, options);
  ASSERT_TRUE(g.ok()) << g.status();
  // References lie at least 3 d_hex (about 0.039) inside: about (1 - 0.078)^2 of the disks.
  const double inner = std::pow(1 - 2 * 3 * g->hex_spacing, 2) * packing.size();
  EXPECT_NEAR(g->reference_count, inner, 0.03 * inner);
  double far_sum = 0;
  int far_count = 0;
  for (int k = 0; k < 100; ++k) {
    if ((k + 1) * 0.03 * g->hex_spacing < kR * (1 - 1e-9)) {
      EXPECT_EQ(g->value[k], 0);
    }
    if (g->distance[k] >= 2) {
      far_sum += g->value[k];
      ++far_count;
    }
  }
  EXPECT_NEAR(far_sum / far_count, 1.0, 0.05);
  // A polygon no wider than the reach has no reference disk.
  options.max_distance = 50;
  EXPECT_EQ(ComputeRadialDistribution(packing, options).status().code(),
            absl::StatusCode::kFailedPrecondition);
}

TEST(RadialDistributionTest, RefusesBadOptionsAndStops) {
  const Packing packing = LatticePacking({0.1, 0}, {0, 0.1}, 10, 10);
  RadialDistributionOptions options;
  options.bins = 0;
  EXPECT_EQ(ComputeRadialDistribution(packing, options).status().code(),
            absl::StatusCode::kInvalidArgument);
  options.bins = 100;
  options.max_distance = std::nan("");
  EXPECT_EQ(ComputeRadialDistribution(packing, options).status().code(),
            absl::StatusCode::kInvalidArgument);
  options.max_distance = -1;
  EXPECT_EQ(ComputeRadialDistribution(packing, options).status().code(),
            absl::StatusCode::kInvalidArgument);
  // 5 d_hex = 0.54 > half the side.
  options.max_distance = 5;
  const auto too_far = ComputeRadialDistribution(packing, options);
  EXPECT_EQ(too_far.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(too_far.status().message().find("at most 4.65"), std::string::npos) << too_far.status();
  options.shrink_to_fit = true;
  const auto shrunk = ComputeRadialDistribution(packing, options);
  ASSERT_TRUE(shrunk.ok()) << shrunk.status();
  EXPECT_NEAR(shrunk->distance.back(), 0.5 / shrunk->hex_spacing * 0.995, 1e-12);
  Packing one = EmptyTorusPacking(0.1);
  one.Add({0.5, 0.5});
  EXPECT_EQ(ComputeRadialDistribution(one).status().code(), absl::StatusCode::kFailedPrecondition);
  const std::atomic<bool> cancelled{true};
  const RunControl stop(RunControl::Clock::time_point::max(), &cancelled);
  EXPECT_EQ(ComputeRadialDistribution(packing, {}, stop).status().code(),
            absl::StatusCode::kCancelled);
}

}  // namespace
}  // namespace disktune

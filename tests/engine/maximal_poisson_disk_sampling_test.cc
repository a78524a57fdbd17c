#include "server/engine/sampling/maximal_poisson_disk_sampling.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <numeric>
#include <random>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "server/engine/base/status_macros.h"
#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/packing/packing_verifier.h"
#include "tests/engine/welch_t.h"

namespace disktune {
namespace {

Domain Torus(double side = 1.0) { return *Domain::PeriodicSquare(side); }

#define ASSERT_OK_AND_ASSIGN(lhs, expr)                    \
  auto DT_STATUS_CONCAT_(statusor_, __LINE__) = (expr);    \
  ASSERT_TRUE(DT_STATUS_CONCAT_(statusor_, __LINE__).ok()) \
      << DT_STATUS_CONCAT_(statusor_, __LINE__).status();  \
  lhs = *std::move(DT_STATUS_CONCAT_(statusor_, __LINE__))

absl::StatusOr<SizingFunction> Bound(const absl::StatusOr<SizingFunction>& sizing,
                                     const Domain& domain) {
  if (!sizing.ok()) return sizing.status();
  return sizing->BindTo(domain);
}

Domain FromWktFile(const std::string& name) {
  std::ifstream in(std::string(DISKTUNE_TEST_DATA_DIR) + "/" + name);
  std::stringstream text;
  text << in.rdbuf();
  auto domain = Domain::FromWkt(text.str());
  EXPECT_TRUE(domain.ok()) << name << ": " << domain.status();
  return *domain;
}

// Samples and checks the invariants of guide section 4 with the verifier.
PackingStats SampleAndVerify(const Domain& domain, const SizingFunction& sizing, uint64_t seed) {
  auto packing = SampleMaximalPoissonDisks(domain, sizing, seed);
  EXPECT_TRUE(packing.ok()) << packing.status();
  if (!packing.ok()) return {};
  auto stats = VerifyPacking(*packing);
  EXPECT_TRUE(stats.ok()) << stats.status();
  if (!stats.ok()) return {};
  EXPECT_TRUE(stats->conflict_free)
      << "seed " << seed << " min ratio " << stats->min_distance_ratio;
  EXPECT_TRUE(stats->maximal) << "seed " << seed << " gap " << stats->max_gap_ratio << " at ("
                              << stats->max_gap_point.x << ", " << stats->max_gap_point.y << ")";
  EXPECT_GE(stats->min_distance_ratio, 1 - kEps);
  EXPECT_LE(stats->max_gap_ratio, 1 + kEps);
  EXPECT_EQ(stats->disk_count, packing->size());
  for (const Point2& p : packing->centers()) EXPECT_TRUE(domain.Contains(p));
  return *stats;
}

TEST(MaximalPoissonDiskSamplingTest, UniformTorusIsMaximalConflictFreeOverSeeds) {
  const Domain domain = Torus();
  ASSERT_OK_AND_ASSIGN(const SizingFunction sizing, Bound(SizingFunction::Uniform(0.02), domain));
  double density_sum = 0;
  constexpr int kSeeds = 24;
  for (int seed = 1; seed <= kSeeds; ++seed)
    density_sum += SampleAndVerify(domain, sizing, seed).density;
  // Random sequential adsorption jams near 0.547 (guide section 3).
  const double mean = density_sum / kSeeds;
  EXPECT_GE(mean, 0.53);
  EXPECT_LE(mean, 0.57);
}

TEST(MaximalPoissonDiskSamplingTest, UniformTorusOfOtherSides) {
  // Sides that do not divide into whole cells, and tiny tori where the halo wraps several times.
  for (const double side : {1.0, 2.5, 0.37}) {
    const Domain domain = Torus(side);
    for (const double r : {0.011 * side, 0.1 * side, 0.25 * side}) {
      ASSERT_OK_AND_ASSIGN(const SizingFunction sizing, Bound(SizingFunction::Uniform(r), domain));
      for (int seed = 1; seed <= 5; ++seed) SampleAndVerify(domain, sizing, seed);
    }
  }
}

TEST(MaximalPoissonDiskSamplingTest, RadialSizingOnTorusOverSeeds) {
  const Domain domain = Torus();
  ASSERT_OK_AND_ASSIGN(const SizingFunction sizing,
                       Bound(SizingFunction::Radial({0.5, 0.5}, 0.01, 0.25, 0.01, 0.05), domain));
  for (int seed = 1; seed <= 20; ++seed) {
    const PackingStats stats = SampleAndVerify(domain, sizing, seed);
    EXPECT_GT(stats.disk_count, 100);
  }
}

TEST(MaximalPoissonDiskSamplingTest, GridSizingOnTorus) {
  const Domain domain = Torus();
  // A periodic 4 x 4 grid between 0.02 and 0.04: steps of 0.02 over 0.25 are 0.08-Lipschitz.
  std::vector<double> values;
  for (int j = 0; j < 4; ++j) {
    for (int i = 0; i < 4; ++i) values.push_back((i + j) % 2 == 0 ? 0.02 : 0.04);
  }
  ASSERT_OK_AND_ASSIGN(const SizingFunction sizing,
                       Bound(SizingFunction::Grid({{0, 0}, {1, 1}}, 4, 4, values), domain));
  for (int seed = 1; seed <= 20; ++seed) SampleAndVerify(domain, sizing, seed);
}

class PolygonSamplingTest : public testing::TestWithParam<std::string> {};

TEST_P(PolygonSamplingTest, UniformIsMaximalConflictFreeOverSeeds) {
  const Domain domain = FromWktFile(GetParam());
  ASSERT_OK_AND_ASSIGN(const SizingFunction sizing, Bound(SizingFunction::Uniform(0.02), domain));
  for (int seed = 1; seed <= 20; ++seed) SampleAndVerify(domain, sizing, seed);
}

TEST_P(PolygonSamplingTest, LinearSizingIsMaximalConflictFreeOverSeeds) {
  const Domain domain = FromWktFile(GetParam());
  ASSERT_OK_AND_ASSIGN(
      const SizingFunction sizing,
      Bound(SizingFunction::Linear({0, 0}, 0.01, {0.03, 0.02}, 0.01, 0.05), domain));
  for (int seed = 1; seed <= 20; ++seed) SampleAndVerify(domain, sizing, seed);
}

TEST_P(PolygonSamplingTest, RadialSizingIsMaximalConflictFreeOverSeeds) {
  const Domain domain = FromWktFile(GetParam());
  ASSERT_OK_AND_ASSIGN(const SizingFunction sizing,
                       Bound(SizingFunction::Radial({0.2, 0.2}, 0.008, 0.3, 0.008, 0.06), domain));
  for (int seed = 1; seed <= 20; ++seed) SampleAndVerify(domain, sizing, seed);
}

INSTANTIATE_TEST_SUITE_P(TestShapes, PolygonSamplingTest,
                         testing::Values("l_shape_holes.wkt", "comb.wkt", "annulus_notch.wkt",
                                         "multipolygon.wkt"),
                         [](const testing::TestParamInfo<std::string>& info) {
                           return info.param.substr(0, info.param.find('.'));
                         });

TEST(MaximalPoissonDiskSamplingTest, DeterministicForASeed) {
  const Domain domain = Torus();
  ASSERT_OK_AND_ASSIGN(const SizingFunction sizing, Bound(SizingFunction::Uniform(0.03), domain));
  auto a = SampleMaximalPoissonDisks(domain, sizing, 42);
  auto b = SampleMaximalPoissonDisks(domain, sizing, 42);
  auto c = SampleMaximalPoissonDisks(domain, sizing, 43);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_EQ(a->centers(), b->centers());
  EXPECT_NE(a->centers(), c->centers());
}

// Blocks of darts and refinement passes split over threads once they are large (about 30,000
// disks and up): the packing must be the same for every thread count, and valid.
TEST(MaximalPoissonDiskSamplingTest, TheThreadCountDoesNotChangeThePacking) {
  const Domain torus = Torus();
  std::ifstream in(std::string(DISKTUNE_TEST_DATA_DIR) + "/l_shape_holes.wkt");
  std::stringstream text;
  text << in.rdbuf();
  ASSERT_OK_AND_ASSIGN(const Domain polygon, Domain::FromWkt(text.str()));
  ASSERT_OK_AND_ASSIGN(const SizingFunction uniform, Bound(SizingFunction::Uniform(0.003), torus));
  ASSERT_OK_AND_ASSIGN(
      const SizingFunction radial,
      Bound(SizingFunction::Radial({0.5, 0.5}, 0.002, 0.004, 0.002, 0.003), polygon));
  for (const auto& [domain, sizing] : {std::pair{&torus, &uniform}, std::pair{&polygon, &radial}}) {
    std::vector<Point2> first;
    for (const int threads : {1, 2, 3}) {
      MpsOptions options;
      options.threads = threads;
      auto packing = SampleMaximalPoissonDisks(*domain, *sizing, 5, RunControl(), options);
      ASSERT_TRUE(packing.ok()) << packing.status();
      ASSERT_GT(packing->size(), 40000);
      if (threads == 1) {
        first = packing->centers();
        const auto stats = VerifyPacking(*packing);
        ASSERT_TRUE(stats.ok());
        EXPECT_TRUE(stats->conflict_free && stats->maximal);
      } else {
        EXPECT_EQ(packing->centers(), first) << threads << " threads";
      }
    }
  }
}

// Issue 9: creates of 1.9 M and 5 M disks on the unit torus came out with a gap of 1.5e-7 r. The
// sampler stopped at the deepest level whose cell coordinates fit in 31 bits (19 for a grid of
// 3,790 cells a side) with active cells left. Forcing that switch at level 2 here, the sampler
// must go on with wide cells, to the same packing, maximal.
TEST(MaximalPoissonDiskSamplingTest, WideCellsBelowTheNarrowLevelsGiveTheSamePacking) {
  const Domain torus = Torus();
  const Domain polygon = FromWktFile("l_shape_holes.wkt");
  ASSERT_OK_AND_ASSIGN(const SizingFunction uniform, Bound(SizingFunction::Uniform(0.01), torus));
  ASSERT_OK_AND_ASSIGN(const SizingFunction radial,
                       Bound(SizingFunction::Radial({0.5, 0.5}, 0.01, 0.05, 0.01, 0.03), polygon));
  for (const auto& [domain, sizing] : {std::pair{&torus, &uniform}, std::pair{&polygon, &radial}}) {
    for (const uint64_t seed : {1, 2, 3}) {
      auto narrow = SampleMaximalPoissonDisks(*domain, *sizing, seed);
      MpsOptions options;
      options.max_narrow_level = 2;
      auto wide = SampleMaximalPoissonDisks(*domain, *sizing, seed, RunControl(), options);
      ASSERT_TRUE(narrow.ok() && wide.ok()) << narrow.status() << wide.status();
      EXPECT_EQ(narrow->centers(), wide->centers()) << "seed " << seed;
      const auto stats = VerifyPacking(*wide);
      ASSERT_TRUE(stats.ok());
      EXPECT_TRUE(stats->conflict_free && stats->maximal)
          << "seed " << seed << " gap " << stats->max_gap_ratio;
    }
  }
}

// Three pinned disks whose circles pass within delta r of a point c leave a sliver of D about
// delta r across that only deep levels reach: 27 for delta = 1e-8, past the level the sampler
// used to stop at (24), and the final level (30) for slivers below the tolerance. On the torus
// the sliver is inside D; on the square it is cut by the boundary (two pinned centres on it).
// Before the fix delta = 3e-9 with seed 2 came out with a gap of 1 + 3e-9 at c.
TEST(MaximalPoissonDiskSamplingTest, SliversBetweenPinnedDisksAreCoveredAtEveryDepth) {
  const Domain torus = Torus();
  ASSERT_OK_AND_ASSIGN(const Domain square, Domain::FromWkt("POLYGON((0 0, 1 0, 1 1, 0 1, 0 0))"));
  const double r = 0.1;
  ASSERT_OK_AND_ASSIGN(const SizingFunction on_torus, Bound(SizingFunction::Uniform(r), torus));
  ASSERT_OK_AND_ASSIGN(const SizingFunction on_square, Bound(SizingFunction::Uniform(r), square));
  for (const double delta : {1e-6, 1e-8, 5e-9, 3e-9, 2e-9, 1e-10, 1e-13}) {
    const double d = r * (1 + delta);
    const Point2 c{0.5, 0.5};
    std::vector<Point2> around;  // at 90, 210 and 330 degrees from c
    for (int k = 0; k < 3; ++k) {
      const double a = std::numbers::pi / 2 + k * 2 * std::numbers::pi / 3;
      around.push_back({c.x + d * std::cos(a), c.y + d * std::sin(a)});
    }
    const std::vector<Point2> at_edge = {{0.5 - d, 0}, {0.5 + d, 0}, {0.5, d}};
    for (const uint64_t seed : {1, 2, 3, 4, 5, 6}) {
      for (const auto& [domain, sizing, pinned] :
           {std::tuple{&torus, &on_torus, &std::as_const(around)},
            std::tuple{&square, &on_square, &at_edge}}) {
        auto packing = SampleMaximalPoissonDisks(*domain, *sizing, *pinned, seed);
        ASSERT_TRUE(packing.ok()) << packing.status();
        const auto stats = VerifyPacking(*packing);
        ASSERT_TRUE(stats.ok());
        EXPECT_TRUE(stats->conflict_free) << "delta " << delta << " seed " << seed;
        EXPECT_TRUE(stats->maximal)
            << "delta " << delta << " seed " << seed << " gap " << stats->max_gap_ratio << " at ("
            << stats->max_gap_point.x << ", " << stats->max_gap_point.y << ")";
        for (const Point2& p : packing->centers()) EXPECT_TRUE(domain->Contains(p));
      }
    }
  }
}

TEST(MaximalPoissonDiskSamplingTest, EstimateIsCloseToTheCount) {
  const Domain domain = Torus();
  ASSERT_OK_AND_ASSIGN(const SizingFunction sizing, Bound(SizingFunction::Uniform(0.005), domain));
  const double estimate = EstimateMpsDiskCount(domain, sizing);
  auto packing = SampleMaximalPoissonDisks(domain, sizing, 7);
  ASSERT_TRUE(packing.ok());
  EXPECT_NEAR(static_cast<double>(packing->size()) / estimate, 1.0, 0.03);
}

TEST(MaximalPoissonDiskSamplingTest, GridCellEstimateFollowsTheSmallestRadius) {
  const Domain domain = Torus();
  ASSERT_OK_AND_ASSIGN(const SizingFunction uniform, Bound(SizingFunction::Uniform(0.01), domain));
  // Cells of side 0.01 / sqrt(2): ceil(141.42...) = 142 a side.
  EXPECT_EQ(EstimateMpsGridCells(domain, uniform), 142.0 * 142.0);
  ASSERT_OK_AND_ASSIGN(const SizingFunction radial,
                       Bound(SizingFunction::Radial({0.5, 0.5}, 0.001, 0.2, 0.001, 0.05), domain));
  EXPECT_EQ(EstimateMpsGridCells(domain, radial), 1415.0 * 1415.0);
}

TEST(MaximalPoissonDiskSamplingTest, StopsOnCancellationAndDeadline) {
  const Domain domain = Torus();
  ASSERT_OK_AND_ASSIGN(const SizingFunction sizing, Bound(SizingFunction::Uniform(0.002), domain));
  std::atomic<bool> cancelled{true};
  const RunControl cancel(RunControl::Clock::time_point::max(), &cancelled);
  EXPECT_EQ(SampleMaximalPoissonDisks(domain, sizing, 1, cancel).status().code(),
            absl::StatusCode::kCancelled);
  std::atomic<bool> never{false};
  const RunControl late(RunControl::Clock::now(), &never);
  EXPECT_EQ(SampleMaximalPoissonDisks(domain, sizing, 1, late).status().code(),
            absl::StatusCode::kDeadlineExceeded);
}

TEST(MaximalPoissonDiskSamplingTest, ReportsProgress) {
  const Domain domain = Torus();
  ASSERT_OK_AND_ASSIGN(const SizingFunction sizing, Bound(SizingFunction::Uniform(0.002), domain));
  std::atomic<bool> never{false};
  int reports = 0;
  double last = 0;
  const RunControl control(RunControl::Clock::time_point::max(), &never, [&](const Progress& p) {
    ++reports;
    EXPECT_GE(p.fraction_done, last);
    last = p.fraction_done;
  });
  ASSERT_TRUE(SampleMaximalPoissonDisks(domain, sizing, 1, control).ok());
  EXPECT_GE(reports, 2);
  EXPECT_EQ(last, 1.0);
}

// --- Unbiasedness ----------------------------------------------------------------------------
// The reference is plain dart throwing over the whole torus with an exact stopping rule, which is
// unbiased by construction: every accepted dart is uniform over the uncovered part.

struct Sample {
  std::vector<Point2> centers;
};

double TorusDistance2(Point2 a, Point2 b) {
  double dx = std::abs(a.x - b.x), dy = std::abs(a.y - b.y);
  dx = std::min(dx, 1 - dx);
  dy = std::min(dy, 1 - dy);
  return dx * dx + dy * dy;
}

// Exact: the union of the disks leaves some area of the unit torus uncovered iff some crossing of
// two circles lies strictly inside no third disk (a void is bounded by arcs that meet there).
bool HasUncoveredArea(const std::vector<Point2>& c, double r) {
  if (c.size() < 2) return true;
  for (size_t i = 0; i < c.size(); ++i) {
    for (size_t j = i + 1; j < c.size(); ++j) {
      // j's copy nearest i.
      double dx = c[j].x - c[i].x, dy = c[j].y - c[i].y;
      dx -= std::round(dx), dy -= std::round(dy);
      const double d2 = dx * dx + dy * dy;
      if (d2 >= 4 * r * r) continue;
      const double d = std::sqrt(d2), h = std::sqrt(r * r - d2 / 4);
      const Point2 m{c[i].x + dx / 2, c[i].y + dy / 2};
      for (const double s : {1.0, -1.0}) {
        Point2 x{m.x - s * dy / d * h, m.y + s * dx / d * h};
        x.x -= std::floor(x.x), x.y -= std::floor(x.y);
        bool inside_other = false;
        for (size_t k = 0; k < c.size() && !inside_other; ++k) {
          if (k != i && k != j) inside_other = TorusDistance2(x, c[k]) < r * r * (1 - 1e-12);
        }
        if (!inside_other) return true;
      }
    }
  }
  return false;
}

// Darts uniform over a region R that always contains the uncovered area: the cells of a grid
// over the torus that no single disk covers, split when darts keep missing (the last voids of a
// random sequential adsorption are far too small for darts over the whole torus to find). Darts
// uniform over any such superset, with covered ones rejected, keep every accepted centre uniform
// over the uncovered area.
class SupersetDarts {
 public:
  SupersetDarts() {
    for (int y = 0; y < 16; ++y) {
      for (int x = 0; x < 16; ++x) cells_.push_back({x / 16.0, y / 16.0});
    }
  }
  size_t size() const { return cells_.size(); }
  Point2 Draw(std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(0, 1);
    const Point2 lo = cells_[std::uniform_int_distribution<size_t>(0, cells_.size() - 1)(rng)];
    return {lo.x + side_ * u(rng), lo.y + side_ * u(rng)};
  }
  void Split(const std::vector<Point2>& centers, double r) {
    std::vector<Point2> next;
    const double h = side_ / 2;
    for (const Point2& lo : cells_) {
      for (int k = 0; k < 4; ++k) {
        const Point2 c{lo.x + (k & 1) * h, lo.y + (k >> 1) * h};
        const Point2 corners[4] = {c, {c.x + h, c.y}, {c.x, c.y + h}, {c.x + h, c.y + h}};
        const bool covered = std::any_of(centers.begin(), centers.end(), [&](Point2 p) {
          return std::all_of(std::begin(corners), std::end(corners), [&](Point2 q) {
            return TorusDistance2(p, {q.x - std::floor(q.x), q.y - std::floor(q.y)}) <= r * r;
          });
        });
        if (!covered) next.push_back(c);
      }
    }
    cells_ = std::move(next);
    side_ = h;
  }

 private:
  std::vector<Point2> cells_;
  double side_ = 1.0 / 16;
};

// Dart throwing until the exact test says no area is left. With `biased`, every other dart is
// proposed at distance exactly r from the previous disk (boundary sampling, as fast biased
// samplers do): a negative control that the statistics below must tell apart.
Sample DartThrowing(double r, uint64_t seed, bool biased) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  SupersetDarts darts;
  Sample s;
  int64_t misses = 0;
  bool toggle = false;
  while (true) {
    Point2 x = darts.Draw(rng);
    if (biased && !s.centers.empty() && (toggle = !toggle)) {
      const double a = 2 * std::numbers::pi * u(rng);
      x = {s.centers.back().x + r * std::cos(a), s.centers.back().y + r * std::sin(a)};
      x.x -= std::floor(x.x), x.y -= std::floor(x.y);
    }
    const bool covered = std::any_of(s.centers.begin(), s.centers.end(), [&](Point2 c) {
      return TorusDistance2(x, c) < r * r * (1 - 1e-12);
    });
    if (!covered) {
      s.centers.push_back(x);
      misses = 0;
    } else if (++misses >= std::max<int64_t>(2000, 20 * static_cast<int64_t>(darts.size()))) {
      if (!HasUncoveredArea(s.centers, r)) return s;
      darts.Split(s.centers, r);
      misses = 0;
    }
  }
}

// Per-sample statistics: the disk count and the mean nearest-neighbour distance over r.
struct Statistics {
  double count = 0;
  double mean_nn = 0;
};

Statistics Measure(const std::vector<Point2>& c, double r) {
  double nn_sum = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    double best = 1e300;
    for (size_t j = 0; j < c.size(); ++j) {
      if (j != i) best = std::min(best, TorusDistance2(c[i], c[j]));
    }
    nn_sum += std::sqrt(best) / r;
  }
  return {static_cast<double>(c.size()), nn_sum / static_cast<double>(c.size())};
}

TEST(MaximalPoissonDiskSamplingTest, MatchesUnbiasedReferenceDartThrowing) {
  constexpr double kR = 0.1;  // about 70 disks a sample
  constexpr int kSeeds = 300;
  const Domain domain = Torus();
  ASSERT_OK_AND_ASSIGN(const SizingFunction sizing, Bound(SizingFunction::Uniform(kR), domain));
  std::vector<double> mps_count, mps_nn, ref_count, ref_nn, bias_count, bias_nn;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    auto packing = SampleMaximalPoissonDisks(domain, sizing, 1000 + seed);
    ASSERT_TRUE(packing.ok());
    const Statistics m = Measure(packing->centers(), kR);
    mps_count.push_back(m.count);
    mps_nn.push_back(m.mean_nn);
    const Statistics f = Measure(DartThrowing(kR, 5000 + seed, false).centers, kR);
    ref_count.push_back(f.count);
    ref_nn.push_back(f.mean_nn);
    if (seed <= 100) {
      const Statistics b = Measure(DartThrowing(kR, 9000 + seed, true).centers, kR);
      bias_count.push_back(b.count);
      bias_nn.push_back(b.mean_nn);
    }
  }
  // Same process: the differences stay within noise (|t| < 4 fails by chance about once in
  // 15,000 runs; the seeds are fixed, so the outcome is too).
  std::printf("t: count %.2f nn %.2f biased count %.2f nn %.2f; mean count mps %.2f\n",
              WelchT(mps_count, ref_count), WelchT(mps_nn, ref_nn), WelchT(bias_count, ref_count),
              WelchT(bias_nn, ref_nn),
              std::accumulate(mps_count.begin(), mps_count.end(), 0.0) / mps_count.size());
  EXPECT_LT(std::abs(WelchT(mps_count, ref_count)), 4.0);
  EXPECT_LT(std::abs(WelchT(mps_nn, ref_nn)), 4.0);
  // The biased sampler is told apart by the same statistics.
  EXPECT_GT(std::abs(WelchT(bias_count, ref_count)) + std::abs(WelchT(bias_nn, ref_nn)), 8.0);
}

}  // namespace
}  // namespace disktune

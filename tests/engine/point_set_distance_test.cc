#include "server/engine/analysis/point_set_distance.h"

#include <atomic>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "gtest/gtest.h"
#include "server/engine/domain/domain.h"

namespace disktune {
namespace {

Domain Square2() { return *Domain::FromWkt("POLYGON((0 0, 2 0, 2 2, 0 2, 0 0))"); }

TEST(PointSetDistanceTest, IdenticalSetsAreAtZero) {
  const std::vector<Point2> a = {{0.1, 0.2}, {1.5, 1.1}, {0.7, 1.9}};
  for (const Domain& d : {Square2(), *Domain::PeriodicSquare(2.0)}) {
    absl::StatusOr<PointSetDistance> r = ComputePointSetDistance(d, a, a);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_EQ(r->hausdorff, 0);
    EXPECT_EQ(r->rms, 0);
    EXPECT_EQ(r->a_to_b.max, 0);
    EXPECT_EQ(r->b_to_a.rms, 0);
    EXPECT_DOUBLE_EQ(r->diagonal, 2 * std::sqrt(2.0));
  }
}

TEST(PointSetDistanceTest, HandMadeSets) {
  const std::vector<Point2> a = {{0, 0}, {1, 0}};
  const std::vector<Point2> b = {{0, 0}};
  absl::StatusOr<PointSetDistance> r = ComputePointSetDistance(Square2(), a, b);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_DOUBLE_EQ(r->a_to_b.max, 1);
  EXPECT_DOUBLE_EQ(r->a_to_b.rms, std::sqrt(0.5));
  EXPECT_EQ(r->b_to_a.max, 0);
  EXPECT_EQ(r->b_to_a.rms, 0);
  EXPECT_DOUBLE_EQ(r->hausdorff, 1);
  EXPECT_DOUBLE_EQ(r->rms, std::sqrt(1.0 / 3));
  EXPECT_DOUBLE_EQ(r->percent(r->hausdorff), 100 / (2 * std::sqrt(2.0)));

  // 3-4-5 distances, points outside D allowed.
  const std::vector<Point2> c = {{0, 0}, {10, 0}};
  const std::vector<Point2> e = {{3, 4}, {10, 5}};
  r = ComputePointSetDistance(Square2(), c, e);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_DOUBLE_EQ(r->a_to_b.max, 5);
  EXPECT_DOUBLE_EQ(r->a_to_b.rms, 5);
  EXPECT_DOUBLE_EQ(r->b_to_a.max, 5);
  EXPECT_DOUBLE_EQ(r->hausdorff, 5);
}

TEST(PointSetDistanceTest, TorusUsesTheMinimumImage) {
  const Domain torus = *Domain::PeriodicSquare(1.0);
  const std::vector<Point2> a = {{0.05, 0.5}};
  const std::vector<Point2> b = {{0.95, 0.5}, {0.5, 0.5}};
  absl::StatusOr<PointSetDistance> r = ComputePointSetDistance(torus, a, b);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_NEAR(r->a_to_b.max, 0.1, 1e-15);
  EXPECT_NEAR(r->b_to_a.max, 0.45, 1e-15);
  EXPECT_NEAR(r->hausdorff, 0.45, 1e-15);
  // Across a corner, and a point given outside the square (wrapped).
  const std::vector<Point2> c = {{0.02, 0.01}};
  const std::vector<Point2> e = {{1.97, -0.03}};
  r = ComputePointSetDistance(torus, c, e);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_NEAR(r->hausdorff, std::hypot(0.05, 0.04), 1e-12);  // via (0.97, 0.97)
}

double BruteSquared(const Domain& d, Point2 q, const std::vector<Point2>& to) {
  double best = std::numeric_limits<double>::infinity();
  for (const Point2& p : to) best = std::min(best, d.SquaredDistance(d.Wrap(q), d.Wrap(p)));
  return best;
}

TEST(PointSetDistanceTest, MatchesBruteForceOnRandomSets) {
  std::mt19937_64 rng(42);
  const Domain torus = *Domain::PeriodicSquare(2.0);
  for (const Domain& d : {Square2(), torus}) {
    for (const int na : {1, 7, 500, 3000}) {
      std::uniform_real_distribution<double> u(0, 2);
      std::vector<Point2> a(na), b(na / 3 + 1);
      for (Point2& p : a) p = {u(rng), u(rng)};
      // b clustered in a corner: many empty cells, long ring searches.
      for (Point2& p : b) p = {0.3 * u(rng), 0.2 * u(rng)};
      absl::StatusOr<PointSetDistance> r = ComputePointSetDistance(d, a, b);
      ASSERT_TRUE(r.ok()) << r.status();
      double max_ab = 0, sum_ab = 0, max_ba = 0, sum_ba = 0;
      for (const Point2& p : a) {
        const double d2 = BruteSquared(d, p, b);
        max_ab = std::max(max_ab, d2), sum_ab += d2;
      }
      for (const Point2& p : b) {
        const double d2 = BruteSquared(d, p, a);
        max_ba = std::max(max_ba, d2), sum_ba += d2;
      }
      EXPECT_DOUBLE_EQ(r->a_to_b.max, std::sqrt(max_ab)) << na;
      EXPECT_DOUBLE_EQ(r->b_to_a.max, std::sqrt(max_ba)) << na;
      EXPECT_NEAR(r->a_to_b.rms, std::sqrt(sum_ab / a.size()), 1e-12);
      EXPECT_NEAR(r->b_to_a.rms, std::sqrt(sum_ba / b.size()), 1e-12);
      EXPECT_NEAR(r->rms, std::sqrt((sum_ab + sum_ba) / (a.size() + b.size())), 1e-12);
    }
  }
}

TEST(PointSetDistanceTest, CollinearSets) {
  std::vector<Point2> a, b;
  for (int i = 0; i < 100; ++i) a.push_back({0.01 * i, 1});
  for (int i = 0; i < 50; ++i) b.push_back({0.02 * i + 0.005, 1});
  absl::StatusOr<PointSetDistance> r = ComputePointSetDistance(Square2(), a, b);
  ASSERT_TRUE(r.ok()) << r.status();
  // Every point of either set is 0.005 from the nearest of the other.
  EXPECT_NEAR(r->a_to_b.max, 0.005, 1e-12);
  EXPECT_NEAR(r->a_to_b.rms, 0.005, 1e-12);
  EXPECT_NEAR(r->b_to_a.max, 0.005, 1e-12);
  EXPECT_NEAR(r->hausdorff, 0.005, 1e-12);
}

TEST(PointSetDistanceTest, RejectsEmptyOrNonFiniteAndStops) {
  const std::vector<Point2> a = {{0, 0}};
  const std::vector<Point2> none;
  const std::vector<Point2> nan = {{NAN, 0}};
  EXPECT_EQ(ComputePointSetDistance(Square2(), a, none).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ComputePointSetDistance(Square2(), none, a).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ComputePointSetDistance(Square2(), a, nan).status().code(),
            absl::StatusCode::kInvalidArgument);
  std::atomic<bool> cancelled{true};
  EXPECT_EQ(ComputePointSetDistance(Square2(), a, a,
                                    RunControl(RunControl::Clock::time_point::max(), &cancelled))
                .status()
                .code(),
            absl::StatusCode::kCancelled);
}

}  // namespace
}  // namespace disktune

// 3D point-set distances (issue 13, Table 3 on surfaces): against brute force on random sets
// (in a box, on a sphere, clustered far from each other) over several seeds, hand-made sets, the
// surface reference comparison's counts and unit, bad input and stopping.
#include "server/engine/analysis/point_set_distance3.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <random>
#include <tuple>
#include <vector>

#include "gtest/gtest.h"
#include "server/engine/analysis/reference_comparison.h"
#include "tests/engine/surface_test_util.h"

namespace disktune {
namespace {

double BruteSquared(Point3 q, const std::vector<Point3>& to) {
  double best = std::numeric_limits<double>::infinity();
  for (const Point3& p : to) best = std::min(best, SquaredDistance(q, p));
  return best;
}

void ExpectBruteForce(const std::vector<Point3>& a, const std::vector<Point3>& b) {
  absl::StatusOr<PointSetDistance> r = ComputePointSetDistance3(a, b, 2.0);
  ASSERT_TRUE(r.ok()) << r.status();
  double max_ab = 0, sum_ab = 0, max_ba = 0, sum_ba = 0;
  for (const Point3& p : a) {
    const double d2 = BruteSquared(p, b);
    max_ab = std::max(max_ab, d2), sum_ab += d2;
  }
  for (const Point3& p : b) {
    const double d2 = BruteSquared(p, a);
    max_ba = std::max(max_ba, d2), sum_ba += d2;
  }
  const double na = static_cast<double>(a.size()), nb = static_cast<double>(b.size());
  EXPECT_DOUBLE_EQ(r->a_to_b.max, std::sqrt(max_ab));
  EXPECT_DOUBLE_EQ(r->b_to_a.max, std::sqrt(max_ba));
  EXPECT_DOUBLE_EQ(r->hausdorff, std::sqrt(std::max(max_ab, max_ba)));
  EXPECT_NEAR(r->a_to_b.rms, std::sqrt(sum_ab / na), 1e-12);
  EXPECT_NEAR(r->b_to_a.rms, std::sqrt(sum_ba / nb), 1e-12);
  EXPECT_NEAR(r->rms, std::sqrt((sum_ab + sum_ba) / (na + nb)), 1e-12);
  EXPECT_EQ(r->diagonal, 2.0);
}

Point3 OnSphere(std::mt19937_64& rng, double radius) {
  std::normal_distribution<double> n(0, 1);
  const Vector3 v{n(rng), n(rng), n(rng)};
  return Point3{} + (radius / Length(v)) * v;
}

TEST(PointSetDistance3Test, MatchesBruteForceInABox) {
  for (const uint64_t seed : {1, 2, 3, 4}) {
    SCOPED_TRACE(seed);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    for (const int na : {1, 9, 400, 2500}) {
      std::vector<Point3> a(static_cast<size_t>(na)), b(static_cast<size_t>(na / 3 + 1));
      for (Point3& p : a) p = {u(rng), u(rng), u(rng)};
      for (Point3& p : b) p = {u(rng), 0.3 * u(rng), 0.1 * u(rng)};  // a flat slab of the box
      ExpectBruteForce(a, b);
    }
  }
}

// Points of a surface, as the packings are: the initial set and a jittered subset of it.
TEST(PointSetDistance3Test, MatchesBruteForceOnASphere) {
  for (const uint64_t seed : {5, 6, 7}) {
    SCOPED_TRACE(seed);
    std::mt19937_64 rng(seed);
    std::vector<Point3> initial(3000);
    for (Point3& p : initial) p = OnSphere(rng, 1);
    std::vector<Point3> tuned;
    std::uniform_real_distribution<double> u(-0.02, 0.02);
    for (size_t i = 0; i < initial.size(); i += 1 + (i % 7 == 0)) {
      const Point3 p = initial[i] + Vector3{u(rng), u(rng), u(rng)};
      tuned.push_back(Point3{} + (1 / Length(p - Point3{})) * (p - Point3{}));
    }
    ExpectBruteForce(tuned, initial);
  }
}

// Two clusters far apart (every query far from the other set: the grid search gives way to the
// scan) and a set with every point the same.
TEST(PointSetDistance3Test, MatchesBruteForceOnFarClustersAndRepeatedPoints) {
  for (const uint64_t seed : {8, 9}) {
    SCOPED_TRACE(seed);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0, 0.01);
    std::vector<Point3> a(300), b(200);
    for (Point3& p : a) p = {u(rng), u(rng), u(rng)};
    for (Point3& p : b) p = {100 + u(rng), -50 + u(rng), 7 + u(rng)};
    ExpectBruteForce(a, b);
    const std::vector<Point3> same(50, Point3{0.5, 0.5, 0.5});
    ExpectBruteForce(a, same);
    ExpectBruteForce(same, same);
  }
}

TEST(PointSetDistance3Test, HandMadeSets) {
  const std::vector<Point3> a = {{0, 0, 0}, {0, 0, 1}};
  const std::vector<Point3> b = {{0, 0, 0}};
  absl::StatusOr<PointSetDistance> r = ComputePointSetDistance3(a, b, 4);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_DOUBLE_EQ(r->a_to_b.max, 1);
  EXPECT_DOUBLE_EQ(r->a_to_b.rms, std::sqrt(0.5));
  EXPECT_EQ(r->b_to_a.max, 0);
  EXPECT_DOUBLE_EQ(r->hausdorff, 1);
  EXPECT_DOUBLE_EQ(r->rms, std::sqrt(1.0 / 3));
  EXPECT_DOUBLE_EQ(r->percent(r->hausdorff), 25);
  const std::vector<Point3> c = {{1, 2, 2}};  // |c| = 3
  r = ComputePointSetDistance3(b, c, 0);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_DOUBLE_EQ(r->hausdorff, 3);
  EXPECT_EQ(r->percent(r->hausdorff), 0);  // no diagonal, no percentage
}

TEST(PointSetDistance3Test, SurfaceComparisonCountsAndUnit) {
  const SurfaceMesh mesh = MakeSurface(CubeMesh(2));
  const std::vector<Point3> initial = {{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 2}};
  const std::vector<Point3> now = {{0, 0, 0}, {2, 0, 1}, {2, 2, 0}};
  absl::StatusOr<ReferenceComparison> r = CompareSurfaceWithInitial(mesh, now, initial);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->initial_vertex_count, 4);
  EXPECT_EQ(r->vertex_count, 3);
  EXPECT_DOUBLE_EQ(r->vertex_count_change_percent, -25);
  ASSERT_TRUE(r->distance.has_value());
  EXPECT_DOUBLE_EQ(r->distance->diagonal, 2 * std::sqrt(3.0));
  EXPECT_DOUBLE_EQ(r->distance->a_to_b.max, 1);
  EXPECT_DOUBLE_EQ(r->distance->b_to_a.max, 2 * std::sqrt(2.0));  // (0, 2, 2) to (0, 0, 0)
  r = CompareSurfaceWithInitial(mesh, initial, initial);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->distance->hausdorff, 0);
  EXPECT_EQ(r->vertex_count_change_percent, 0);
  r = CompareSurfaceWithInitial(mesh, {}, initial);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->distance.has_value());
}

TEST(PointSetDistance3Test, RejectsBadInputAndStops) {
  const std::vector<Point3> a = {{0, 0, 0}};
  const std::vector<Point3> none;
  const std::vector<Point3> nan = {{0, NAN, 0}};
  const std::vector<Point3> inf = {{0, 0, INFINITY}};
  for (const auto& [x, y, diagonal] : {std::tuple{a, none, 1.0},
                                       {none, a, 1.0},
                                       {a, nan, 1.0},
                                       {inf, a, 1.0},
                                       {a, a, -1.0},
                                       {a, a, NAN}}) {
    EXPECT_EQ(ComputePointSetDistance3(x, y, diagonal).status().code(),
              absl::StatusCode::kInvalidArgument);
  }
  std::atomic<bool> cancelled{true};
  EXPECT_EQ(ComputePointSetDistance3(a, a, 1,
                                     RunControl(RunControl::Clock::time_point::max(), &cancelled))
                .status()
                .code(),
            absl::StatusCode::kCancelled);
}

}  // namespace
}  // namespace disktune

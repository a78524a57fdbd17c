#include "server/engine/domain/sizing_function.h"

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace disktune {
namespace {

using ::testing::HasSubstr;

template <typename T>
void ExpectInvalid(const absl::StatusOr<T>& result, const std::string& substring) {
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(result.status().message()), HasSubstr(substring));
}

Domain Torus(double side) { return *Domain::PeriodicSquare(side); }

Domain LShape() {
  return *Domain::FromWkt(
      "POLYGON ((0 0, 1 0, 1 0.4, 0.4 0.4, 0.4 1, 0 1, 0 0), (0.1 0.1, 0.3 0.1, 0.3 0.3, 0.1 0.3, "
      "0.1 0.1))");
}

// Checks min_radius() <= r(x) <= max_radius() at random points of D.
void ExpectBoundsHold(const SizingFunction& f, const Domain& d, uint64_t seed) {
  std::mt19937_64 rng(seed);
  const Box2& b = d.bounding_box();
  std::uniform_real_distribution<double> ux(b.lo.x, b.hi.x), uy(b.lo.y, b.hi.y);
  int tested = 0;
  for (int k = 0; k < 20000; ++k) {
    const Point2 p{ux(rng), uy(rng)};
    if (!d.Contains(p)) continue;
    ++tested;
    const double r = f.Radius(p);
    ASSERT_GE(r, f.min_radius()) << p.x << " " << p.y;
    ASSERT_LE(r, f.max_radius()) << p.x << " " << p.y;
  }
  EXPECT_GT(tested, 1000);
}

TEST(SizingFunctionTest, UniformBindsAndIntegrates) {
  const absl::StatusOr<SizingFunction> f = SizingFunction::Uniform(0.02);
  ASSERT_TRUE(f.ok());
  const absl::StatusOr<SizingFunction> bound = f->BindTo(Torus(1.0));
  ASSERT_TRUE(bound.ok()) << bound.status();
  EXPECT_TRUE(bound->uniform());
  EXPECT_EQ(bound->Radius({0.3, 0.7}), 0.02);
  EXPECT_EQ(bound->min_radius(), 0.02);
  EXPECT_EQ(bound->max_radius(), 0.02);
  EXPECT_DOUBLE_EQ(bound->InverseSquareIntegral(Torus(1.0)), 2500.0);
  const Domain l = LShape();
  EXPECT_DOUBLE_EQ(f->BindTo(l)->InverseSquareIntegral(l), 0.6 / (0.02 * 0.02));
  EXPECT_EQ(f->ToString(), "uniform r = 0.02");
}

TEST(SizingFunctionTest, FactoryErrors) {
  ExpectInvalid(SizingFunction::Uniform(0), "radius 0 must be finite and > 0");
  ExpectInvalid(SizingFunction::Uniform(NAN), "must be finite");
  ExpectInvalid(SizingFunction::Uniform(INFINITY), "must be finite");
  ExpectInvalid(SizingFunction::Linear({0, 0}, 0.01, {1.2, 0.5}, 0.01, 0.1),
                "sizing gradient magnitude 1.3 exceeds 1: r must be 1-Lipschitz (|r(x) - r(y)| "
                "<= |x - y|)");
  ExpectInvalid(SizingFunction::Linear({0, 0}, 0.01, {0.1, 0}, 0, 0.1), "r_min 0 must be > 0");
  ExpectInvalid(SizingFunction::Linear({0, 0}, 0.01, {0.1, 0}, 0.2, 0.1),
                "r_min 0.2 exceeds r_max 0.1");
  ExpectInvalid(SizingFunction::Linear({NAN, 0}, 0.01, {0.1, 0}, 0.01, 0.1), "origin x");
  ExpectInvalid(SizingFunction::Radial({0, 0}, 0.01, -1.5, 0.01, 0.1),
                "slope magnitude 1.5 exceeds 1");
  ExpectInvalid(SizingFunction::Radial({0, 0}, INFINITY, 0.5, 0.01, 0.1), "r_center");
  const Box2 unit{{0, 0}, {1, 1}};
  ExpectInvalid(SizingFunction::Grid(unit, 1, 2, {1, 1}), "1 x 2 nodes; it needs at least 2 x 2");
  ExpectInvalid(SizingFunction::Grid(unit, 2, 2, {1, 1, 1}), "3 values but nx * ny = 4");
  ExpectInvalid(SizingFunction::Grid(unit, 2, 2, {1, 1, -1, 1}), "value 2 (i = 0, j = 1) is -1");
  ExpectInvalid(SizingFunction::Grid(unit, 2, 2, {1, 1, NAN, 1}), "must be finite and > 0");
  ExpectInvalid(SizingFunction::Grid({{0, 0}, {0, 1}}, 2, 2, {1, 1, 1, 1}), "both sides");
  ExpectInvalid(SizingFunction::Grid(unit, 2001, 2001, {}), "more than the limit 4000000");
}

TEST(SizingFunctionTest, GridLipschitzCheck) {
  const Box2 unit{{0, 0}, {1, 1}};
  // Per cell: sqrt((max|dx|/hx)^2 + (max|dy|/hy)^2) = sqrt(0.6^2 + 0.8^2) = 1: accepted.
  EXPECT_TRUE(SizingFunction::Grid(unit, 2, 2, {1.0, 1.6, 1.8, 2.4}).ok());
  // 0.7 and 0.8 give sqrt(1.13) > 1 even though each direction alone is below 1.
  ExpectInvalid(SizingFunction::Grid(unit, 2, 2, {1.0, 1.7, 1.8, 2.5}),
                "grid gradient magnitude 1.063");
  // Spacing matters: the same values on a larger extent are fine.
  EXPECT_TRUE(SizingFunction::Grid({{0, 0}, {2, 2}}, 2, 2, {1.0, 1.7, 1.8, 2.5}).ok());
}

TEST(SizingFunctionTest, LinearValuesAndBounds) {
  const absl::StatusOr<SizingFunction> f =
      SizingFunction::Linear({0, 0}, 0.01, {0.03, 0.01}, 0.012, 0.035);
  ASSERT_TRUE(f.ok()) << f.status();
  const Domain l = LShape();
  const absl::StatusOr<SizingFunction> b = f->BindTo(l);
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_DOUBLE_EQ(b->Radius({0.5, 0.2}), 0.01 + 0.015 + 0.002);
  EXPECT_DOUBLE_EQ(b->Radius({0, 0}), 0.012);  // clamped below
  // Over the L: min at (0, 0) clamps to 0.012; max at (1, 0.4): 0.01 + 0.03 + 0.004 clamps.
  EXPECT_DOUBLE_EQ(b->min_radius(), 0.012);
  EXPECT_DOUBLE_EQ(b->max_radius(), 0.035);
  ExpectBoundsHold(*b, l, 1);
  ExpectInvalid(f->BindTo(Torus(1.0)), "a linear gradient is not periodic; use radial or grid");
  // A zero gradient is constant, hence periodic.
  const absl::StatusOr<SizingFunction> flat =
      SizingFunction::Linear({0, 0}, 0.02, {0, 0}, 0.01, 0.03);
  ASSERT_TRUE(flat.ok());
  const absl::StatusOr<SizingFunction> fb = flat->BindTo(Torus(1.0));
  ASSERT_TRUE(fb.ok()) << fb.status();
  EXPECT_EQ(fb->min_radius(), 0.02);
  EXPECT_EQ(fb->max_radius(), 0.02);
}

TEST(SizingFunctionTest, RadialOnTorusUsesPeriodicDistance) {
  const absl::StatusOr<SizingFunction> f = SizingFunction::Radial({0.1, 0.1}, 0.01, 0.1, 0.01, 0.2);
  ASSERT_TRUE(f.ok());
  const Domain torus = Torus(1.0);
  const absl::StatusOr<SizingFunction> b = f->BindTo(torus);
  ASSERT_TRUE(b.ok()) << b.status();
  // (0.9, 0.1) is 0.2 from the centre across the seam, not 0.8.
  EXPECT_NEAR(b->Radius({0.9, 0.1}), 0.01 + 0.1 * 0.2, 1e-15);
  EXPECT_NEAR(b->Radius({0.6, 0.6}), 0.01 + 0.1 * 0.5 * std::sqrt(2.0), 1e-15);
  EXPECT_EQ(b->min_radius(), 0.01);
  EXPECT_NEAR(b->max_radius(), 0.01 + 0.1 * std::sqrt(0.5), 1e-15);
  ExpectBoundsHold(*b, torus, 2);
  // Unbound, the distance is Euclidean.
  EXPECT_NEAR(f->Radius({0.9, 0.1}), 0.01 + 0.1 * 0.8, 1e-15);
}

TEST(SizingFunctionTest, RadialOnPolygonBounds) {
  const Domain l = LShape();
  // Centre outside D (in the L's notch): the distance to D is 0.6 * sqrt(2) - ... at (0.4, 0.4).
  const absl::StatusOr<SizingFunction> f = SizingFunction::Radial({0.8, 0.8}, 0.01, 0.05, 0.001, 1);
  ASSERT_TRUE(f.ok());
  const absl::StatusOr<SizingFunction> b = f->BindTo(l);
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_NEAR(b->min_radius(), 0.01 + 0.05 * 0.4, 1e-15);  // nearest points (0.8, 0.4), (0.4, 0.8)
  EXPECT_NEAR(b->max_radius(), 0.01 + 0.05 * 0.8 * std::sqrt(2.0), 1e-15);  // the vertex (0, 0)
  ExpectBoundsHold(*b, l, 3);
  // Decreasing with distance.
  const absl::StatusOr<SizingFunction> g = SizingFunction::Radial({0.2, 0.2}, 0.05, -0.02, 0.01, 1);
  ASSERT_TRUE(g.ok());
  const absl::StatusOr<SizingFunction> gb = g->BindTo(l);
  ASSERT_TRUE(gb.ok()) << gb.status();
  ExpectBoundsHold(*gb, l, 4);
  // The centre lies in the hole, 0.1 from D.
  EXPECT_NEAR(gb->max_radius(), 0.05 - 0.02 * 0.1, 1e-15);
}

TEST(SizingFunctionTest, GridInterpolatesAndBounds) {
  const Box2 unit{{0, 0}, {1, 1}};
  // r = 0.01 + 0.02 x + 0.01 y at the nodes: bilinear reproduces it exactly.
  std::vector<double> v;
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 5; ++i) v.push_back(0.01 + 0.02 * i / 4.0 + 0.01 * j / 2.0);
  }
  const absl::StatusOr<SizingFunction> f = SizingFunction::Grid(unit, 5, 3, v);
  ASSERT_TRUE(f.ok()) << f.status();
  const Domain l = LShape();
  const absl::StatusOr<SizingFunction> b = f->BindTo(l);
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_NEAR(b->Radius({0.37, 0.81}), 0.01 + 0.02 * 0.37 + 0.01 * 0.81, 1e-15);
  EXPECT_NEAR(b->Radius({1.5, -3}), 0.03, 1e-15);  // clamped to the extent
  EXPECT_NEAR(b->min_radius(), 0.01, 1e-15);
  EXPECT_NEAR(b->max_radius(), 0.04, 1e-15);
  ExpectBoundsHold(*b, l, 5);
}

TEST(SizingFunctionTest, GridOnTorus) {
  const Domain torus = Torus(1.0);
  // 4 x 4 periodic nodes spaced 0.25: node i at x = i / 4; the cell from x = 0.75 wraps to 0.
  std::vector<double> v(16, 0.02);
  v[3] = 0.04;  // node (3, 0) at (0.75, 0)
  const absl::StatusOr<SizingFunction> f = SizingFunction::Grid({{0, 0}, {1, 1}}, 4, 4, v);
  ASSERT_TRUE(f.ok()) << f.status();
  const absl::StatusOr<SizingFunction> b = f->BindTo(torus);
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_NEAR(b->Radius({0.75, 0}), 0.04, 1e-15);
  EXPECT_NEAR(b->Radius({0.875, 0}), 0.03, 1e-15);   // halfway to node (0, 0) across the seam
  EXPECT_NEAR(b->Radius({-0.125, 1}), 0.03, 1e-15);  // the same point, wrapped
  EXPECT_NEAR(b->Radius({0.5, 0.5}), 0.02, 1e-15);
  ExpectBoundsHold(*b, torus, 6);
  ExpectInvalid(SizingFunction::Grid({{0, 0}, {2, 1}}, 4, 4, v)->BindTo(torus),
                "must span [0, 1]^2");
  // Fine non-periodically (spacing 1/7) but too steep periodically: the seam joins 0.23 to
  // 0.02 over 1/8.
  std::vector<double> ramp;
  for (int j = 0; j < 8; ++j) {
    for (int i = 0; i < 8; ++i) ramp.push_back(0.02 + 0.03 * i);
  }
  const absl::StatusOr<SizingFunction> r = SizingFunction::Grid({{0, 0}, {1, 1}}, 8, 8, ramp);
  ASSERT_TRUE(r.ok()) << r.status();
  ExpectInvalid(r->BindTo(torus), "periodic grid gradient magnitude");
}

TEST(SizingFunctionTest, BindRejectsLargeRadii) {
  ExpectInvalid(SizingFunction::Uniform(0.3)->BindTo(Torus(1.0)),
                "exceeds 0.25 * torus side = 0.25: a disk must not wrap onto itself");
  EXPECT_TRUE(SizingFunction::Uniform(0.25)->BindTo(Torus(1.0)).ok());
  ExpectInvalid(SizingFunction::Radial({0, 0}, 0.1, 1, 0.1, 0.9)->BindTo(Torus(1.0)),
                "exceeds 0.25 * torus side");
  ExpectInvalid(SizingFunction::Uniform(2)->BindTo(LShape()),
                "exceeds the diagonal of the domain's bounding box");
}

TEST(SizingFunctionTest, InverseSquareIntegralRadial) {
  // r = clamp(0.01 + 0.5 |x - c|, 0.01, 0.25) on the unit torus with c at the centre, against a
  // fine brute-force midpoint sum.
  const Domain torus = Torus(1.0);
  const absl::StatusOr<SizingFunction> bound =
      SizingFunction::Radial({0.5, 0.5}, 0.01, 0.5, 0.01, 0.25)->BindTo(torus);
  ASSERT_TRUE(bound.ok()) << bound.status();
  const SizingFunction& f = *bound;
  double exact = 0;
  const int n = 2048;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double r = f.Radius({(i + 0.5) / n, (j + 0.5) / n});
      exact += 1 / (r * r);
    }
  }
  exact /= static_cast<double>(n) * n;
  EXPECT_NEAR(f.InverseSquareIntegral(torus), exact, 0.02 * exact);
  // On a polygon, only cells inside count: the L-shaped domain with a constant-valued radial.
  const Domain l = LShape();
  const absl::StatusOr<SizingFunction> c =
      SizingFunction::Radial({0, 0}, 0.05, 0, 0.01, 1)->BindTo(l);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_NEAR(c->InverseSquareIntegral(l), 0.6 / (0.05 * 0.05), 0.01 * 0.6 / (0.05 * 0.05));
}

}  // namespace
}  // namespace disktune

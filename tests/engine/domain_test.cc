#include "server/engine/domain/domain.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "server/engine/domain/sizing_function.h"
#include "tests/engine/boundary_test_util.h"

namespace disktune {
namespace {

using ::testing::HasSubstr;

std::string DataPath(const std::string& name) {
  std::string here = __FILE__;  // .../tests/engine/domain_test.cc
  here.resize(here.rfind('/'));
  here.resize(here.rfind('/'));
  return here + "/data/" + name;
}

Domain LoadDomain(const std::string& name) {
  std::ifstream in(DataPath(name));
  std::stringstream text;
  text << in.rdbuf();
  absl::StatusOr<Domain> d = Domain::FromWkt(text.str());
  EXPECT_TRUE(d.ok()) << name << ": " << d.status();
  return *std::move(d);
}

void ExpectInvalid(const std::string& wkt, const std::string& substring) {
  const absl::StatusOr<Domain> d = Domain::FromWkt(wkt);
  ASSERT_FALSE(d.ok()) << wkt;
  EXPECT_EQ(d.status().code(), absl::StatusCode::kInvalidArgument) << wkt;
  EXPECT_THAT(std::string(d.status().message()), HasSubstr(substring)) << wkt;
}

bool SegmentMeetsBox(const Segment2& s, const Box2& b) {
  // Dense sampling is enough for a brute-force reference away from tangencies.
  for (int k = 0; k <= 4000; ++k) {
    const double t = k / 4000.0;
    if (b.Contains(s.a + t * (s.b - s.a))) return true;
  }
  return false;
}

double Cross3(Point2 o, Point2 a, Point2 b) { return Cross(a - o, b - o); }

std::vector<Point2> ConvexHull(std::vector<Point2> pts) {
  std::sort(pts.begin(), pts.end(),
            [](Point2 a, Point2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  if (pts.size() < 3) return pts;
  std::vector<Point2> h(2 * pts.size());
  size_t k = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && Cross3(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
    h[k++] = pts[i];
  }
  for (size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && Cross3(h[k - 2], h[k - 1], pts[i - 1]) <= 0) --k;
    h[k++] = pts[i - 1];
  }
  h.resize(k - 1);
  return h;
}

bool InHull(const std::vector<Point2>& hull, Point2 p, double tol) {
  if (hull.size() < 3) return false;
  for (size_t i = 0; i < hull.size(); ++i) {
    const Point2 a = hull[i], b = hull[(i + 1) % hull.size()];
    if (Cross3(a, b, p) < -tol * Distance(a, b)) return false;
  }
  return true;
}

const char* const kShapes[] = {"l_shape_holes.wkt", "comb.wkt", "annulus_notch.wkt",
                               "multipolygon.wkt"};

// ---------------------------------------------------------------- torus

TEST(DomainTorusTest, ContainsIsHalfOpen) {
  absl::StatusOr<Domain> torus = Domain::PeriodicSquare(2.0);
  ASSERT_TRUE(torus.ok());
  EXPECT_TRUE(torus->periodic());
  EXPECT_EQ(torus->side(), 2.0);
  EXPECT_EQ(torus->area(), 4.0);
  EXPECT_EQ(torus->bounding_box().hi, (Point2{2, 2}));
  EXPECT_TRUE(torus->Contains({0, 0}));
  EXPECT_TRUE(torus->Contains({1.999, 1.5}));
  EXPECT_FALSE(torus->Contains({2.0, 1.0}));
  EXPECT_FALSE(torus->Contains({1.0, -1e-300}));
  EXPECT_TRUE(torus->vertices().empty());
  EXPECT_TRUE(torus->boundary().empty());
  EXPECT_EQ(torus->ToString(), "periodic square of side 2");
}

TEST(DomainTorusTest, WrapEdgeCases) {
  absl::StatusOr<Domain> torus = Domain::PeriodicSquare(1.0);
  ASSERT_TRUE(torus.ok());
  for (const Point2 p : {Point2{-1e-18, 3.25}, Point2{-1e-300, -0.0}, Point2{1.0, -1.0},
                         Point2{-2.5, 7.75}, Point2{1e15 + 0.5, -1e-17}}) {
    const Point2 w = torus->Wrap(p);
    EXPECT_GE(w.x, 0.0) << p.x;
    EXPECT_LT(w.x, 1.0) << p.x;
    EXPECT_GE(w.y, 0.0) << p.y;
    EXPECT_LT(w.y, 1.0) << p.y;
    EXPECT_TRUE(torus->Contains(w));
  }
  EXPECT_EQ(torus->Wrap({-2.5, 7.75}), (Point2{0.5, 0.75}));
  EXPECT_EQ(torus->Wrap({1.0, 0.25}), (Point2{0.0, 0.25}));
  EXPECT_EQ(torus->Wrap({0.5, 0.25}), (Point2{0.5, 0.25}));
}

TEST(DomainTorusTest, DisplacementIsMinimumImage) {
  absl::StatusOr<Domain> torus = Domain::PeriodicSquare(1.0);
  ASSERT_TRUE(torus.ok());
  const Vector2 d = torus->Displacement({0.05, 0.9}, {0.95, 0.1});
  EXPECT_NEAR(d.x, -0.1, 1e-15);
  EXPECT_NEAR(d.y, 0.2, 1e-15);
  EXPECT_NEAR(torus->SquaredDistance({0.05, 0.9}, {0.95, 0.1}), 0.05, 1e-15);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  for (int k = 0; k < 10000; ++k) {
    const Point2 a{u(rng), u(rng)}, b{u(rng), u(rng)};
    const Vector2 v = torus->Displacement(a, b);
    EXPECT_LE(std::abs(v.x), 0.5);
    EXPECT_LE(std::abs(v.y), 0.5);
    // b is a + v modulo 1.
    const Point2 w = torus->Wrap(a + v);
    EXPECT_NEAR(std::remainder(w.x - b.x, 1.0), 0, 1e-15);
    EXPECT_NEAR(std::remainder(w.y - b.y, 1.0), 0, 1e-15);
  }
}

TEST(DomainTorusTest, ClassifyAndClipVertices) {
  absl::StatusOr<Domain> torus = Domain::PeriodicSquare(1.0);
  ASSERT_TRUE(torus.ok());
  const Box2 box{{0.25, 0.5}, {0.5, 0.75}};
  EXPECT_EQ(torus->Classify(box), BoxRelation::kInside);
  EXPECT_EQ(torus->Classify({{0, 0}, {1, 1}}), BoxRelation::kInside);
  std::vector<Point2> out;
  torus->AppendClipVertices(box, &out);
  EXPECT_EQ(out, (std::vector<Point2>{{0.25, 0.5}, {0.5, 0.5}, {0.5, 0.75}, {0.25, 0.75}}));
}

TEST(DomainTorusTest, RejectsBadSide) {
  for (double side : {0.0, -1.0, double{NAN}, double{INFINITY}}) {
    const absl::StatusOr<Domain> d = Domain::PeriodicSquare(side);
    EXPECT_EQ(d.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(d.status().message()), HasSubstr("must be finite and > 0"));
  }
}

// ---------------------------------------------------------------- validation

TEST(DomainValidationTest, NormalisesOrientationAndDropsDuplicates) {
  // Clockwise outer ring with a repeated vertex, counter-clockwise hole.
  absl::StatusOr<Domain> d =
      Domain::FromWkt("POLYGON ((0 0, 0 4, 4 4, 4 4, 4 0, 0 0), (1 1, 2 1, 2 2, 1 2, 1 1))");
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(d->area(), 15.0);
  const Ring& outer = d->polygons()[0].rings[0];
  const Ring& hole = d->polygons()[0].rings[1];
  EXPECT_EQ(outer.size(), 4u);
  EXPECT_EQ(hole.size(), 4u);
  double a_outer = 0, a_hole = 0;
  for (size_t k = 0; k < 4; ++k) {
    a_outer += Cross(outer[k] - Point2{}, outer[(k + 1) % 4] - Point2{});
    a_hole += Cross(hole[k] - Point2{}, hole[(k + 1) % 4] - Point2{});
  }
  EXPECT_GT(a_outer, 0);  // counter-clockwise
  EXPECT_LT(a_hole, 0);   // clockwise
  EXPECT_EQ(d->vertices().size(), 8u);
  EXPECT_EQ(d->boundary().size(), 8u);
  EXPECT_EQ(d->bounding_box().lo, (Point2{0, 0}));
  EXPECT_EQ(d->bounding_box().hi, (Point2{4, 4}));
}

TEST(DomainValidationTest, UnclosedRingIsAccepted) {
  absl::StatusOr<Domain> d = Domain::Polygonal({Polygon{{Ring{{0, 0}, {2, 0}, {0, 2}}}}});
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(d->area(), 2.0);
}

TEST(DomainValidationTest, RejectsBowTie) {
  ExpectInvalid("POLYGON ((0 0, 2 2, 2 0, 0 2, 0 0))",
                "the outer ring of polygon 0 intersects itself at (1, 1)");
}

TEST(DomainValidationTest, RejectsSelfTouchingRing) {
  // The vertex (2, 0) lies on the edge from (0, 0) to (4, 0)... via a pinch at (2, 2).
  ExpectInvalid("POLYGON ((0 0, 4 0, 4 4, 2 2, 3 4, 1 4, 2 2, 0 4, 0 0))",
                "intersects itself at (2, 2)");
}

TEST(DomainValidationTest, RejectsSpike) {
  ExpectInvalid("POLYGON ((0 0, 4 0, 4 4, 4 2, 0 4, 0 0))", "folds back on itself at (4, 4)");
}

TEST(DomainValidationTest, RejectsHoleOutside) {
  ExpectInvalid("POLYGON ((0 0, 1 0, 1 1, 0 1, 0 0), (2 2, 3 2, 3 3, 2 2))",
                "hole 1 of polygon 0 lies outside its outer ring");
}

TEST(DomainValidationTest, RejectsCrossingRings) {
  ExpectInvalid("POLYGON ((0 0, 4 0, 4 4, 0 4, 0 0), (3 1, 5 1, 5 2, 3 2, 3 1))",
                "the outer ring of polygon 0 and hole 1 of polygon 0 meet at (4, ");
}

TEST(DomainValidationTest, RejectsTouchingRings) {
  ExpectInvalid("POLYGON ((0 0, 4 0, 4 4, 0 4, 0 0), (4 2, 3 1, 3 3, 4 2))", "meet at (4, 2)");
}

TEST(DomainValidationTest, RejectsNestedAndOverlappingHoles) {
  ExpectInvalid(
      "POLYGON ((0 0, 10 0, 10 10, 0 10, 0 0), (1 1, 9 1, 9 9, 1 9, 1 1), (2 2, 3 2, 3 3, 2 2))",
      "hole 2 of polygon 0 lies inside hole 1 of polygon 0");
  ExpectInvalid(
      "POLYGON ((0 0, 10 0, 10 10, 0 10, 0 0), (1 1, 5 1, 5 5, 1 5, 1 1), (4 4, 6 4, 6 6, 4 4))",
      "hole 1 of polygon 0 and hole 2 of polygon 0 meet");
}

TEST(DomainValidationTest, MultiPolygonRules) {
  ExpectInvalid("MULTIPOLYGON (((0 0, 2 0, 2 2, 0 2, 0 0)), ((1 1, 3 1, 3 3, 1 3, 1 1)))",
                "polygons 0 and 1 meet at");
  ExpectInvalid("MULTIPOLYGON (((0 0, 9 0, 9 9, 0 9, 0 0)), ((1 1, 3 1, 3 3, 1 3, 1 1)))",
                "polygon 1 lies inside polygon 0");
  ExpectInvalid("MULTIPOLYGON (((1 1, 3 1, 3 3, 1 3, 1 1)), ((0 0, 9 0, 9 9, 0 9, 0 0)))",
                "polygon 0 lies inside polygon 1");
  // An island inside another polygon's hole is disjoint from it.
  absl::StatusOr<Domain> d = Domain::FromWkt(
      "MULTIPOLYGON (((0 0, 9 0, 9 9, 0 9, 0 0), (1 1, 8 1, 8 8, 1 8, 1 1)), "
      "((2 2, 3 2, 3 3, 2 3, 2 2)))");
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(d->area(), 81.0 - 49.0 + 1.0);
  EXPECT_TRUE(d->Contains({2.5, 2.5}));
  EXPECT_FALSE(d->Contains({1.5, 2.5}));
  EXPECT_TRUE(d->Contains({0.5, 2.5}));
}

TEST(DomainValidationTest, RejectsDegenerateRings) {
  ExpectInvalid("POLYGON ((0 0, 1 1, 2 2, 0 0))", "has zero area (its vertices are collinear)");
  ExpectInvalid("POLYGON ((0 0, 1 0, 1 0, 0 0))",
                "has 2 distinct vertices; a ring needs at least 3");
  ExpectInvalid("POLYGON ((0 0, 2 0, 2 2, 0 2, 0 0), (1 1, 1.5 1, 1 1))",
                "hole 1 of polygon 0 has 2 distinct vertices");
  const absl::StatusOr<Domain> nan = Domain::Polygonal({Polygon{{Ring{{0, 0}, {1, 0}, {NAN, 1}}}}});
  EXPECT_EQ(nan.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(nan.status().message()), HasSubstr("vertex 2 of the outer ring"));
  EXPECT_EQ(Domain::Polygonal({}).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(Domain::Polygonal({Polygon{}}).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(DomainValidationTest, PropagatesWktErrors) {
  ExpectInvalid("POLYGON EMPTY", "empty geometry");
}

TEST(DomainValidationTest, LargeCircleIsFast) {
  // 10^5 vertices: the bucket grid keeps validation near-linear (a pairwise check would not).
  const int n = 100000;
  Ring outer, hole;
  for (int k = 0; k < n; ++k) {
    const double t = 2 * M_PI * k / n;
    outer.push_back({std::cos(t), std::sin(t)});
    hole.push_back({0.5 * std::cos(t), 0.5 * std::sin(t)});
  }
  absl::StatusOr<Domain> d = Domain::Polygonal({Polygon{{outer, hole}}});
  ASSERT_TRUE(d.ok()) << d.status();
  const double ring_area = 0.5 * n * std::sin(2 * M_PI / n);
  EXPECT_NEAR(d->area(), ring_area * 0.75, 1e-9);
  EXPECT_TRUE(d->Contains({0.75, 0}));
  EXPECT_FALSE(d->Contains({0.25, 0}));
  EXPECT_FALSE(d->Contains({1.01, 0}));
  // The same ring with one vertex pushed across the hole is caught.
  outer[n / 4] = {0.0, 0.2};
  const absl::StatusOr<Domain> bad = Domain::Polygonal({Polygon{{outer, hole}}});
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("meet at"));
}

// ---------------------------------------------------------------- the test shapes

TEST(DomainShapesTest, AreasAreExact) {
  EXPECT_NEAR(LoadDomain("l_shape_holes.wkt").area(), 0.64 - 0.08, 1e-15);
  EXPECT_NEAR(LoadDomain("comb.wkt").area(), 0.2 + 5 * 0.5 * 0.1 * 0.7 - 0.06, 1e-15);
  EXPECT_NEAR(LoadDomain("multipolygon.wkt").area(), 0.12 + 0.2, 1e-15);
  const double s = std::sin(2 * M_PI / 64);
  const double annulus = 32 * s * (0.45 * 0.45 - 0.2 * 0.2) - (0.45 - 0.3) * 0.45 * s;
  EXPECT_NEAR(LoadDomain("annulus_notch.wkt").area(), annulus, 1e-15);
}

TEST(DomainShapesTest, WktRoundTrip) {
  for (const char* name : kShapes) {
    const Domain d = LoadDomain(name);
    const absl::StatusOr<Domain> again = Domain::FromWkt(d.ToString());
    ASSERT_TRUE(again.ok()) << name << ": " << again.status();
    EXPECT_EQ(again->area(), d.area()) << name;
    ASSERT_EQ(again->polygons().size(), d.polygons().size());
    for (size_t p = 0; p < d.polygons().size(); ++p) {
      ASSERT_EQ(again->polygons()[p].rings.size(), d.polygons()[p].rings.size());
      for (size_t r = 0; r < d.polygons()[p].rings.size(); ++r) {
        EXPECT_EQ(again->polygons()[p].rings[r], d.polygons()[p].rings[r]) << name;
      }
    }
  }
}

TEST(DomainShapesTest, ContainsMatchesBruteForce) {
  for (const char* name : kShapes) {
    const Domain d = LoadDomain(name);
    for (uint64_t seed : {1, 2, 3}) {
      std::mt19937_64 rng(seed);
      std::uniform_real_distribution<double> u(-0.1, 1.1);
      for (int k = 0; k < 20000; ++k) {
        const Point2 p{u(rng), u(rng)};
        if (DistanceToBoundary(d, p) < 1e-9) continue;
        ASSERT_EQ(d.Contains(p), BruteInside(d, p))
            << name << " seed " << seed << " at " << p.x << " " << p.y;
      }
    }
    // Vertices and edge midpoints are in the closed domain.
    for (const Segment2& s : d.boundary()) {
      EXPECT_TRUE(d.Contains(s.a)) << name;
      EXPECT_TRUE(d.Contains(s.a + 0.5 * (s.b - s.a))) << name;
    }
  }
}

std::vector<Box2> RandomBoxes(const Domain& d, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-0.1, 1.1);
  std::uniform_real_distribution<double> size(0.001, 0.2);
  std::vector<Box2> boxes;
  for (int k = 0; k < 400; ++k) {
    const Point2 lo{u(rng), u(rng)};
    const double w = size(rng), h = size(rng);
    boxes.push_back({lo, {lo.x + w, lo.y + h}});
  }
  // Small boxes centred at or near every vertex: the sharp corners.
  for (const Point2& v : d.vertices()) {
    for (double r : {0.003, 0.02}) {
      boxes.push_back({{v.x - r, v.y - r}, {v.x + r, v.y + r}});
      boxes.push_back({{v.x - 0.3 * r, v.y - 1.7 * r}, {v.x + 1.1 * r, v.y + 0.2 * r}});
    }
  }
  return boxes;
}

TEST(DomainShapesTest, ClassifyMatchesBruteForce) {
  for (const char* name : kShapes) {
    const Domain d = LoadDomain(name);
    for (uint64_t seed : {4, 5}) {
      for (const Box2& box : RandomBoxes(d, seed)) {
        bool meets = false;
        for (const Segment2& s : d.boundary()) meets = meets || SegmentMeetsBox(s, box);
        const BoxRelation want =
            meets ? BoxRelation::kCrossesBoundary
                  : (BruteInside(d, {0.5 * (box.lo.x + box.hi.x), 0.5 * (box.lo.y + box.hi.y)})
                         ? BoxRelation::kInside
                         : BoxRelation::kOutside);
        ASSERT_EQ(d.Classify(box), want)
            << name << " box " << box.lo.x << " " << box.lo.y << " " << box.hi.x << " " << box.hi.y;
      }
    }
  }
}

TEST(DomainShapesTest, ClipVerticesHullCoversBoxIntersection) {
  for (const char* name : kShapes) {
    const Domain d = LoadDomain(name);
    std::mt19937_64 rng(6);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<Point2> out;
    for (const Box2& box : RandomBoxes(d, 6)) {
      out.clear();
      d.AppendClipVertices(box, &out);
      const double tol = 1e-12;
      for (const Point2& q : out) {
        ASSERT_TRUE(q.x >= box.lo.x - tol && q.x <= box.hi.x + tol && q.y >= box.lo.y - tol &&
                    q.y <= box.hi.y + tol);
        ASSERT_TRUE(BruteInside(d, q) || DistanceToBoundary(d, q) < 1e-12)
            << name << " " << q.x << " " << q.y;
      }
      const std::vector<Point2> hull = ConvexHull(out);
      bool any_inside = false;
      for (int k = 0; k < 300; ++k) {
        const Point2 p{box.lo.x + u(rng) * box.width(), box.lo.y + u(rng) * box.height()};
        if (!BruteInside(d, p)) continue;
        any_inside = true;
        ASSERT_TRUE(InHull(hull, p, 1e-12)) << name << " box " << box.lo.x << " " << box.lo.y;
      }
      if (d.Classify(box) == BoxRelation::kOutside) {
        EXPECT_TRUE(out.empty());
      }
      if (d.Classify(box) == BoxRelation::kInside) {
        EXPECT_EQ(out.size(), 4u);
      }
      (void)any_inside;
    }
  }
}

TEST(DomainShapesTest, ClipVerticesAtCombTip) {
  const Domain d = LoadDomain("comb.wkt");
  std::vector<Point2> out;
  d.AppendClipVertices({{0.49, 0.8}, {0.51, 1.0}}, &out);
  // The apex (0.5, 0.9) and the two crossings with the bottom side y = 0.8; no corner is in D.
  std::vector<Point2> hull = ConvexHull(out);
  ASSERT_EQ(hull.size(), 3u);
  EXPECT_THAT(out, ::testing::Contains(Point2{0.5, 0.9}));
  for (const Point2& q : hull) EXPECT_NEAR(std::max(q.y, 0.8), q.y, 1e-15);
}

}  // namespace
}  // namespace disktune

namespace disktune {
namespace {

// Found by the black-box suite: a torus of side 1e-300 with r = 1e-301 (about 70 disks) came back
// as "about -nan disks": its area underflows to 0. Such scales are refused with the range, as are
// radii outside it.
TEST(DomainScaleTest, SidesAndRadiiOutsideThePredicatesRangeAreRefused) {
  for (const double side : {1e-300, 1e-101, 1e101, 1e300}) {
    const auto torus = Domain::PeriodicSquare(side);
    EXPECT_EQ(torus.status().code(), absl::StatusCode::kInvalidArgument) << side;
    EXPECT_NE(torus.status().message().find("must lie in [1e-100, 1e+100]"), std::string::npos)
        << torus.status();
  }
  EXPECT_TRUE(Domain::PeriodicSquare(1e-100).ok());
  EXPECT_TRUE(Domain::PeriodicSquare(1e100).ok());
  const Domain small = *Domain::PeriodicSquare(1e-90);
  const auto tiny = SizingFunction::Uniform(1e-101)->BindTo(small);
  EXPECT_EQ(tiny.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(SizingFunction::Uniform(1e-92)->BindTo(small).ok());
}

}  // namespace
}  // namespace disktune

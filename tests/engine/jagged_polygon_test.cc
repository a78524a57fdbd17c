// Jagged polygon boundaries (issue 9 item 2): sawtooth polygons with many teeth, smaller or taller
// than r, whose sampling was quadratic in the vertex count. Their packings must be conflict-free
// and maximal as any, the point location and clip vertices of their dense edge index must agree
// with brute force, and validation must still name the place where a ring crosses itself.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/packing/packing_verifier.h"
#include "server/engine/sampling/boundary_sampling.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"
#include "tests/engine/boundary_test_util.h"

namespace disktune {
namespace {

using ::testing::HasSubstr;

// The unit square whose bottom side is m teeth of width 1/m and height `tooth` (2m + 3 vertices):
// vertex 2k is (k/m, 0), vertex 2k + 1 the apex ((k + 1/2)/m, tooth).
Ring SawtoothSquare(int m, double tooth) {
  Ring ring;
  for (int k = 0; k < m; ++k) {
    ring.push_back({static_cast<double>(k) / m, 0});
    ring.push_back({(k + 0.5) / m, tooth});
  }
  ring.push_back({1, 0});
  ring.push_back({1, 1});
  ring.push_back({0, 1});
  return ring;
}

// A strip m long and 10 high whose bottom is m unit teeth of height 1 (the long shape).
Ring SawtoothStrip(int m) {
  Ring ring;
  for (int k = 0; k < m; ++k) {
    ring.push_back({static_cast<double>(k), 0});
    ring.push_back({k + 0.5, 1});
  }
  ring.push_back({static_cast<double>(m), 0});
  ring.push_back({static_cast<double>(m), 10});
  ring.push_back({0, 10});
  return ring;
}

Domain MakeDomain(Ring ring) {
  absl::StatusOr<Domain> d = Domain::Polygonal({Polygon{{std::move(ring)}}});
  EXPECT_TRUE(d.ok()) << d.status();
  return *std::move(d);
}

struct Shape {
  const char* name;
  Ring ring;
  double radius;
};

std::vector<Shape> Shapes() {
  return {
      {"teeth smaller than r", SawtoothSquare(2000, 0.006), 0.02},
      {"teeth taller than r", SawtoothSquare(2000, 0.2), 0.02},
      {"strip of unit teeth", SawtoothStrip(1500), 2},
  };
}

TEST(JaggedPolygonTest, ContainsMatchesBruteForce) {
  for (const Shape& shape : Shapes()) {
    const Domain d = MakeDomain(shape.ring);
    const Box2& box = d.bounding_box();
    std::mt19937_64 rng(7);
    // Half the points in the band of the teeth, where every cell lists edges.
    const double band = std::max(shape.ring[1].y, 1.0 * (box.height() > 5)) * 1.2;
    std::uniform_real_distribution<double> ux(box.lo.x - 0.01, box.hi.x + 0.01);
    std::uniform_real_distribution<double> uy(box.lo.y - 0.01, box.hi.y + 0.01);
    std::uniform_real_distribution<double> uband(-0.1 * band, band);
    std::vector<Point2> points;
    for (int k = 0; k < 20000; ++k) points.push_back({ux(rng), k % 2 ? uy(rng) : uband(rng)});
    // Points straight above or beside vertices: the path of the point location passes through
    // them, where the half-open rules must agree.
    for (size_t k = 0; k < shape.ring.size(); k += 7) {
      const Point2 v = shape.ring[k];
      points.push_back({v.x, v.y + 0.37 * band});
      points.push_back({v.x + 0.001, v.y});
      points.push_back({v.x, uband(rng)});
    }
    const double tol = 1e-9 * std::max(box.width(), box.height());
    int checked = 0;
    for (const Point2& p : points) {
      if (DistanceToBoundary(d, p) < tol) continue;
      ASSERT_EQ(d.Contains(p), BruteInside(d, p)) << shape.name << " at " << p.x << " " << p.y;
      ++checked;
    }
    EXPECT_GT(checked, 20000) << shape.name;
    for (const Segment2& s : d.boundary()) {
      ASSERT_TRUE(d.Contains(s.a)) << shape.name;
      ASSERT_TRUE(d.Contains(s.a + 0.5 * (s.b - s.a))) << shape.name;
    }
  }
}

TEST(JaggedPolygonTest, ClipVerticesStreamInOrderAndStop) {
  const Domain d = MakeDomain(SawtoothSquare(2000, 0.2));
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.05, 1.0);
  std::uniform_real_distribution<double> size(0.0005, 0.05);
  for (int k = 0; k < 300; ++k) {
    const Point2 lo{u(rng), u(rng) * 0.3};
    const double w = size(rng);
    const Box2 box{lo, {lo.x + w, lo.y + size(rng)}};
    std::vector<Point2> all;
    d.AppendClipVertices(box, &all);
    std::vector<Point2> streamed;
    EXPECT_TRUE(d.ForEachClipVertex(box, [&](Point2 v) {
      streamed.push_back(v);
      return true;
    }));
    ASSERT_EQ(streamed, all);
    if (all.size() < 3) continue;
    size_t seen = 0;
    EXPECT_FALSE(d.ForEachClipVertex(box, [&](Point2) { return ++seen < 3; }));
    EXPECT_EQ(seen, 3u);
  }
}

TEST(JaggedPolygonTest, PackingsAreConflictFreeAndMaximal) {
  for (const Shape& shape : Shapes()) {
    const Domain d = MakeDomain(shape.ring);
    const SizingFunction sizing = *SizingFunction::Uniform(shape.radius)->BindTo(d);
    for (uint64_t seed : {1, 2, 3}) {
      for (bool conforming : {false, true}) {
        absl::StatusOr<Packing> packing = conforming
                                              ? SampleBoundaryConformingPacking(d, sizing, seed)
                                              : SampleMaximalPoissonDisks(d, sizing, seed);
        ASSERT_TRUE(packing.ok()) << shape.name << ": " << packing.status();
        absl::StatusOr<PackingStats> stats = VerifyPacking(*packing);
        ASSERT_TRUE(stats.ok()) << stats.status();
        EXPECT_TRUE(stats->conflict_free)
            << shape.name << " seed " << seed << " conforming " << conforming
            << " min_distance_ratio " << stats->min_distance_ratio;
        EXPECT_TRUE(stats->maximal) << shape.name << " seed " << seed << " conforming "
                                    << conforming << " max_gap_ratio " << stats->max_gap_ratio;
        for (int32_t i = 0; i < packing->size(); ++i) {
          ASSERT_TRUE(d.Contains(packing->center(i))) << shape.name;
        }
      }
    }
  }
}

// Teeth low enough for square index cells, so that each cell lists about 70 edges and validation
// sweeps them rather than testing every pair; apex k is moved into tooth k + 1.
TEST(JaggedPolygonTest, SelfIntersectionInADenseCellIsReportedWithItsPlace) {
  constexpr int kTeeth = 5000;
  constexpr double kTooth = 0.0002;
  constexpr int kBad = 1234;
  Ring ring = SawtoothSquare(kTeeth, kTooth);
  ring[2 * kBad + 1] = {(kBad + 1.5) / kTeeth, kTooth / 2};
  // Edge 2 kBad runs from (kBad / m, 0) to the moved apex; edge 2 kBad + 2 is the left side of
  // tooth kBad + 1, from ((kBad + 1) / m, 0) to its apex: in units of 1/m from (kBad / m, 0), y =
  // (tooth / 3) x and y = 2 tooth (x - 1) cross at x = 6/5, y = 0.4 tooth.
  const absl::StatusOr<Domain> d = Domain::Polygonal({Polygon{{ring}}});
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.status().code(), absl::StatusCode::kInvalidArgument);
  const std::string message(d.status().message());
  EXPECT_THAT(message, HasSubstr("intersects itself"));
  EXPECT_THAT(message, HasSubstr("(edges 2468 and 2470)")) << message;
  char where[80];
  std::snprintf(where, sizeof(where), "(%.10g, %.10g)", (kBad + 1.2) / kTeeth, 0.4 * kTooth);
  EXPECT_THAT(message, HasSubstr(where)) << message;
  // The same teeth without the fault are valid.
  EXPECT_TRUE(Domain::Polygonal({Polygon{{SawtoothSquare(kTeeth, kTooth)}}}).ok());
}

TEST(JaggedPolygonTest, FoldInADenseCellIsRefused) {
  constexpr int kTeeth = 5000;
  Ring ring = SawtoothSquare(kTeeth, 0.0002);
  // Apex 100 dropped onto the base line past the next base vertex: the ring runs back along
  // itself there.
  ring[201] = {(101 + 0.25) / kTeeth, 0};
  const absl::StatusOr<Domain> d = Domain::Polygonal({Polygon{{ring}}});
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(d.status().message()), HasSubstr("the outer ring of polygon 0"));
}

TEST(JaggedPolygonTest, BoundaryWorkEstimate) {
  const Domain torus = *Domain::PeriodicSquare(1);
  const SizingFunction torus_sizing = *SizingFunction::Uniform(0.01)->BindTo(torus);
  EXPECT_EQ(EstimateMpsBoundaryWork(torus, torus_sizing), 0);
  EXPECT_EQ(EstimateBoundarySamplingWork(torus, torus_sizing), 0);
  // Teeth smaller than r: about 2.5 visits a vertex, whatever the count.
  for (int m : {1000, 10000}) {
    const Domain d = MakeDomain(SawtoothSquare(m, 0.003));
    const SizingFunction sizing = *SizingFunction::Uniform(0.01)->BindTo(d);
    const double n = static_cast<double>(d.boundary().size());
    EXPECT_GT(EstimateMpsBoundaryWork(d, sizing), n);
    EXPECT_LT(EstimateMpsBoundaryWork(d, sizing), 2.5 * n);
  }
  // Teeth 0.3 tall at r = 0.003: each tooth side crosses about 140 base cells.
  const Domain tall = MakeDomain(SawtoothSquare(1000, 0.3));
  const SizingFunction sizing = *SizingFunction::Uniform(0.003)->BindTo(tall);
  EXPECT_GT(EstimateMpsBoundaryWork(tall, sizing), 2000 * 140);
  // Pieces of r / 2: about 2 m 0.3 / 0.0015 of them along the teeth, at 10 visits each.
  EXPECT_GT(EstimateBoundarySamplingWork(tall, sizing), 10 * 2000 * 0.3 / 0.0015);
}

}  // namespace
}  // namespace disktune

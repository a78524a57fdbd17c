#include "server/engine/sampling/boundary_sampling.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "tests/engine/boundary_test_util.h"
#include "tests/engine/packing_test_util.h"

namespace disktune {
namespace {

const char* const kShapes[] = {"annulus_notch.wkt", "comb.wkt", "l_shape_holes.wkt",
                               "multipolygon.wkt"};

SizingFunction Uniform(const Domain& domain, double r) {
  return *SizingFunction::Uniform(r)->BindTo(domain);
}
// r from 0.012 at (0.5, 0.5) growing with slope 0.1 up to 0.04.
SizingFunction Radial(const Domain& domain) {
  return *SizingFunction::Radial({0.5, 0.5}, 0.012, 0.1, 0.012, 0.04)->BindTo(domain);
}

// The invariants of SampleBoundary: on the boundary, vertices first, no conflict, and the disks
// (with the tolerance of guide section 2) cover every edge, checked exactly as a union of chords.
void ExpectPinnedInvariants(const Domain& domain, const SizingFunction& sizing,
                            const BoundarySampling& s, const std::string& where) {
  const std::vector<Point2> vertices = domain.vertices();
  ASSERT_EQ(s.vertex_count + s.skipped_vertex_count, static_cast<int64_t>(vertices.size()))
      << where;
  ASSERT_GE(static_cast<int64_t>(s.centers.size()), s.vertex_count) << where;
  for (int64_t i = 0; i < s.vertex_count; ++i) {
    EXPECT_NE(std::find(vertices.begin(), vertices.end(), s.centers[i]), vertices.end()) << where;
  }
  const double size = std::max(domain.bounding_box().width(), domain.bounding_box().height());
  for (const Point2& p : s.centers) {
    ASSERT_LE(DistanceToBoundary(domain, p), 1e-14 * size) << where;
    ASSERT_TRUE(domain.Contains(p)) << where;
  }
  for (size_t i = 0; i < s.centers.size(); ++i) {
    for (size_t j = i + 1; j < s.centers.size(); ++j) {
      const double r = std::min(sizing.Radius(s.centers[i]), sizing.Radius(s.centers[j]));
      ASSERT_GE(Distance(s.centers[i], s.centers[j]), r)
          << where << ": pinned " << i << " and " << j << " conflict";
    }
  }
  for (const Segment2& e : domain.boundary()) {
    const double length = Distance(e.a, e.b);
    const Vector2 u = (1 / length) * (e.b - e.a);
    std::vector<std::pair<double, double>> chords;
    for (const Point2& p : s.centers) {
      const double r = sizing.Radius(p) * (1 + kEps);
      const double across = Cross(u, p - e.a);
      if (across * across >= r * r) continue;
      const double half = std::sqrt(r * r - across * across);
      const double along = Dot(p - e.a, u);
      chords.emplace_back(along - half, along + half);
    }
    std::sort(chords.begin(), chords.end());
    double reached = 0;
    for (const auto& [lo, hi] : chords) {
      if (reached >= length) break;
      ASSERT_LE(lo, reached) << where << ": edge point at " << reached << " of " << length
                             << " is uncovered";
      reached = std::max(reached, hi);
    }
    ASSERT_GE(reached, length) << where;
  }
}

TEST(SampleBoundaryTest, PinsConflictFreeCoveringDisksOnEveryShape) {
  for (const char* shape : kShapes) {
    const Domain domain = FromWktFile(shape);
    for (const double r : {0.01, 0.03, 0.08}) {
      for (uint64_t seed = 1; seed <= 4; ++seed) {
        const SizingFunction sizing = Uniform(domain, r);
        const auto s = SampleBoundary(domain, sizing, seed);
        ASSERT_TRUE(s.ok()) << s.status();
        ExpectPinnedInvariants(
            domain, sizing, *s,
            std::string(shape) + " r " + std::to_string(r) + " seed " + std::to_string(seed));
        if (r == 0.01) {
          EXPECT_EQ(s->skipped_vertex_count, 0) << shape;
        }
      }
    }
    for (uint64_t seed = 1; seed <= 4; ++seed) {
      const SizingFunction sizing = Radial(domain);
      const auto s = SampleBoundary(domain, sizing, seed);
      ASSERT_TRUE(s.ok()) << s.status();
      ExpectPinnedInvariants(domain, sizing, *s,
                             std::string(shape) + " radial seed " + std::to_string(seed));
    }
  }
}

TEST(SampleBoundaryTest, CloseVerticesKeepTheFirstAndStayCovered) {
  // The comb's spikes are 0.1 wide at the base: with r = 0.08 the base vertices of a spike lie
  // inside each other's disks, so later ones are skipped, and its tips (8 degrees) are sharp.
  const Domain domain = FromWktFile("comb.wkt");
  const SizingFunction sizing = Uniform(domain, 0.08);
  const auto s = SampleBoundary(domain, sizing, 3);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_GT(s->skipped_vertex_count, 0);
  EXPECT_EQ(s->centers[0], (Point2{0, 0}));  // the first vertex is always kept
  ExpectPinnedInvariants(domain, sizing, *s, "comb r 0.08");
}

// Regression: with thousands of pieces the running total of uncovered length kept a round-off
// residue after the last piece was covered, and the loop drew empty pieces forever (L-shape,
// r = 0.001, seed 1).
TEST(SampleBoundaryTest, LongBoundariesTerminate) {
  const Domain domain = FromWktFile("l_shape_holes.wkt");
  const SizingFunction sizing = Uniform(domain, 0.001);
  for (uint64_t seed = 1; seed <= 2; ++seed) {
    const auto s = SampleBoundary(domain, sizing, seed);
    ASSERT_TRUE(s.ok()) << s.status();
    EXPECT_GT(s->centers.size(), 4000u);
    ExpectPinnedInvariants(domain, sizing, *s, "L-shape r 0.001 seed " + std::to_string(seed));
  }
}

TEST(SampleBoundaryTest, DeterministicPerSeed) {
  const Domain domain = FromWktFile("l_shape_holes.wkt");
  const SizingFunction sizing = Uniform(domain, 0.02);
  const auto a = SampleBoundary(domain, sizing, 5);
  const auto b = SampleBoundary(domain, sizing, 5);
  const auto c = SampleBoundary(domain, sizing, 6);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_EQ(a->centers, b->centers);
  EXPECT_NE(a->centers, c->centers);
}

TEST(SampleBoundaryTest, FirstEdgeSampleIsUniformOverTheUncoveredBoundary) {
  // Unit square, r = 0.3: the corners cover 0.3 at each end of every edge, leaving [0.3, 0.7] on
  // each of the 4 edges. The first edge sample must be uniform over those 1.6 units.
  const Domain domain = *Domain::FromWkt("POLYGON ((0 0, 1 0, 1 1, 0 1, 0 0))");
  const SizingFunction sizing = Uniform(domain, 0.3);
  constexpr int kRuns = 4000;
  int per_edge[4] = {0, 0, 0, 0};
  double offset_sum = 0;
  for (int seed = 0; seed < kRuns; ++seed) {
    const auto s = SampleBoundary(domain, sizing, static_cast<uint64_t>(seed));
    ASSERT_TRUE(s.ok());
    ASSERT_EQ(s->vertex_count, 4);
    ASSERT_GT(s->centers.size(), 4u);
    const Point2 p = s->centers[4];
    int edge;
    double offset;
    if (p.y == 0) {
      edge = 0;
      offset = p.x;
    } else if (p.x == 1) {
      edge = 1;
      offset = p.y;
    } else if (p.y == 1) {
      edge = 2;
      offset = 1 - p.x;
    } else {
      ASSERT_EQ(p.x, 0);
      edge = 3;
      offset = 1 - p.y;
    }
    ASSERT_GE(offset, 0.3 - 1e-12);
    ASSERT_LE(offset, 0.7 + 1e-12);
    ++per_edge[edge];
    offset_sum += (offset - 0.3) / 0.4;
  }
  // Binomial(4000, 1/4): sd 27; uniform mean 0.5 with sd 0.0046.
  for (const int n : per_edge) EXPECT_NEAR(n, kRuns / 4, 5 * 27);
  EXPECT_NEAR(offset_sum / kRuns, 0.5, 5 * 0.0046);
}

// The longest sub-segment of a sampling, in radii (the smaller of its ends' radii), over every
// ring; and how many are longer than `bound` radii.
std::pair<double, int> LongestSubsegment(const Domain& domain, const SizingFunction& sizing,
                                         const BoundarySampling& s, double bound) {
  double longest = 0;
  int over = 0;
  for (const Segment2& g : BoundarySubsegments(domain, s.centers)) {
    const double ratio = Distance(g.a, g.b) / std::min(sizing.Radius(g.a), sizing.Radius(g.b));
    longest = std::max(longest, ratio);
    over += ratio > bound ? 1 : 0;
  }
  return {longest, over};
}

TEST(SampleBoundaryTest, RespacedEdgesKeepTheInvariantsAndTheBound) {
  constexpr double kBound = 1.41421356;
  const BoundarySamplingOptions options{.max_subsegment_radii = kBound};
  for (const char* shape : kShapes) {
    const Domain domain = FromWktFile(shape);
    for (const bool radial : {false, true}) {
      const SizingFunction sizing = radial ? Radial(domain) : Uniform(domain, 0.01);
      int over_plain = 0, over_respaced = 0;
      for (uint64_t seed = 1; seed <= 3; ++seed) {
        const std::string where =
            absl::StrCat(shape, radial ? " radial" : " r 0.01", " seed ", seed);
        const auto plain = SampleBoundary(domain, sizing, seed);
        const auto s = SampleBoundary(domain, sizing, seed, options);
        ASSERT_TRUE(plain.ok() && s.ok()) << where;
        ExpectPinnedInvariants(domain, sizing, *s, where);
        EXPECT_EQ(s->vertex_count, plain->vertex_count) << where;
        over_plain += LongestSubsegment(domain, sizing, *plain, kBound).second;
        const auto [longest, over] = LongestSubsegment(domain, sizing, *s, kBound);
        over_respaced += over;
        // The L-shape's edges are long and its corners right angles: every edge is re-spaced.
        if (std::string(shape) == "l_shape_holes.wkt") {
          EXPECT_LE(longest, kBound) << where;
        }
        // Deterministic per seed.
        const auto again = SampleBoundary(domain, sizing, seed, options);
        ASSERT_TRUE(again.ok());
        EXPECT_EQ(again->centers, s->centers) << where;
      }
      EXPECT_GT(over_plain, 0) << shape;
      EXPECT_LT(over_respaced, over_plain) << shape << (radial ? " radial" : "");
    }
  }
}

TEST(SampleBoundaryTest, RespacingBoundsAreChecked) {
  const Domain domain = FromWktFile("l_shape_holes.wkt");
  const SizingFunction sizing = Uniform(domain, 0.02);
  for (const double bad : {0.5, 1.0, 1.01, 2.01, -1.0, std::nan("")}) {
    const auto s = SampleBoundary(domain, sizing, 1, {.max_subsegment_radii = bad});
    EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument) << bad;
  }
  EXPECT_TRUE(SampleBoundary(domain, sizing, 1, {.max_subsegment_radii = 2}).ok());
}

TEST(SampleBoundaryTest, TorusIsRefused) {
  const Domain torus = Torus();
  const auto s = SampleBoundary(torus, Uniform(torus, 0.05), 1);
  EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(BoundarySubsegmentsTest, ChainsThePinnedPointsOfEveryRing) {
  for (const char* shape : kShapes) {
    const Domain domain = FromWktFile(shape);
    // r = 0.01 pins every vertex (the annulus's inner edges are 0.0196 long), so the chain
    // follows the edges exactly.
    const SizingFunction sizing = Uniform(domain, 0.01);
    const auto s = SampleBoundary(domain, sizing, 2);
    ASSERT_TRUE(s.ok());
    ASSERT_EQ(s->skipped_vertex_count, 0);
    const std::vector<Segment2> segments = BoundarySubsegments(domain, s->centers);
    // Every ring is a closed chain of its pinned points: one segment a pinned point.
    EXPECT_EQ(segments.size(), s->centers.size()) << shape;
    double length = 0, perimeter = 0;
    for (const Segment2& seg : segments) {
      length += Distance(seg.a, seg.b);
      // Its middle is on the boundary: the segment follows an edge.
      EXPECT_LE(DistanceToBoundary(domain, {(seg.a.x + seg.b.x) / 2, (seg.a.y + seg.b.y) / 2}),
                1e-12)
          << shape;
    }
    for (const Segment2& e : domain.boundary()) perimeter += Distance(e.a, e.b);
    EXPECT_NEAR(length, perimeter, 1e-9 * perimeter) << shape;
  }
}

// The pinned disks of a conforming packing, in packing order.
std::vector<Point2> PinnedCenters(const Packing& packing) {
  std::vector<Point2> out;
  for (int32_t i = 0; i < packing.size(); ++i) {
    if (packing.pinned(i)) out.push_back(packing.center(i));
  }
  return out;
}

TEST(SampleBoundaryConformingPackingTest, MaximalAroundExactlyTheBoundaryDisks) {
  for (const char* shape : kShapes) {
    const Domain domain = FromWktFile(shape);
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      for (const bool radial : {false, true}) {
        const SizingFunction sizing = radial ? Radial(domain) : Uniform(domain, 0.015);
        const std::string where = std::string(shape) + (radial ? " radial" : " uniform") +
                                  " seed " + std::to_string(seed);
        const auto boundary = SampleBoundary(domain, sizing, seed);
        ASSERT_TRUE(boundary.ok());
        const auto packing = SampleBoundaryConformingPacking(domain, sizing, seed);
        ASSERT_TRUE(packing.ok()) << packing.status();
        ExpectValid(*packing, where);
        ASSERT_EQ(packing->pinned_count(), static_cast<int64_t>(boundary->centers.size())) << where;
        // Every boundary disk is there at exactly its position, and no other disk is pinned.
        std::vector<Point2> pinned = PinnedCenters(*packing);
        std::vector<Point2> expected = boundary->centers;
        const auto less = [](Point2 a, Point2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); };
        std::sort(pinned.begin(), pinned.end(), less);
        std::sort(expected.begin(), expected.end(), less);
        EXPECT_EQ(pinned, expected) << where;
        EXPECT_GT(packing->size(), packing->pinned_count()) << where;
      }
    }
  }
}

TEST(SampleBoundaryConformingPackingTest, RefusesConflictingOrOutsidePinnedDisks) {
  const Domain domain = FromWktFile("l_shape_holes.wkt");
  const SizingFunction sizing = Uniform(domain, 0.02);
  const std::vector<Point2> close = {{0, 0}, {0.01, 0}};
  EXPECT_EQ(SampleMaximalPoissonDisks(domain, sizing, close, 1).status().code(),
            absl::StatusCode::kInvalidArgument);
  const std::vector<Point2> outside = {{0.8, 0.8}};
  EXPECT_EQ(SampleMaximalPoissonDisks(domain, sizing, outside, 1).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(SampleBoundaryConformingPackingTest, WithoutPinnedDisksIsThePlainSampler) {
  const Domain domain = FromWktFile("comb.wkt");
  const SizingFunction sizing = Uniform(domain, 0.02);
  const auto plain = SampleMaximalPoissonDisks(domain, sizing, 9);
  const auto none = SampleMaximalPoissonDisks(domain, sizing, std::span<const Point2>(), 9);
  ASSERT_TRUE(plain.ok() && none.ok());
  EXPECT_EQ(plain->centers(), none->centers());
  EXPECT_EQ(plain->pinned_count(), 0);
}

}  // namespace
}  // namespace disktune

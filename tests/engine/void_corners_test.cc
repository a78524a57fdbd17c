#include "server/engine/phases/void_corners.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "server/engine/domain/sizing_function.h"
#include "server/engine/packing/packing.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"
#include "tests/engine/packing_test_util.h"

namespace disktune {
namespace {

constexpr double kTight = 1e-12;

Packing MakePacking(const Domain& domain, double r, const std::vector<Point2>& centers) {
  Packing packing(domain, *SizingFunction::Uniform(r)->BindTo(domain));
  for (const Point2& c : centers) packing.Add(c);
  return packing;
}

// Every expected point matches exactly one corner within `tol`, and there are no others.
void ExpectCorners(const std::vector<Point2>& corners, const std::vector<Point2>& expected,
                   double tol) {
  ASSERT_EQ(corners.size(), expected.size());
  for (const Point2& e : expected) {
    const int matches = static_cast<int>(std::count_if(
        corners.begin(), corners.end(), [&](Point2 c) { return Distance(c, e) <= tol; }));
    EXPECT_EQ(matches, 1) << "expected corner (" << e.x << ", " << e.y << ")";
  }
}

// Six neighbours on a ring of radius 1.5 r: adjacent circles cross at distance
// r (1.5 cos 30 - sqrt(1 - 0.75^2)) from the removed centre, at angles 30 + 60 k degrees.
std::vector<Point2> HexRing(Point2 c, double ring) {
  std::vector<Point2> out;
  for (int k = 0; k < 6; ++k) {
    const double t = k * std::numbers::pi / 3;
    out.push_back({c.x + ring * std::cos(t), c.y + ring * std::sin(t)});
  }
  return out;
}

std::vector<Point2> HexRingCorners(Point2 c, double r) {
  const double rho = r * (1.5 * std::sqrt(3.0) / 2 - std::sqrt(7.0) / 4);
  std::vector<Point2> out;
  for (int k = 0; k < 6; ++k) {
    const double t = std::numbers::pi / 6 + k * std::numbers::pi / 3;
    out.push_back({c.x + rho * std::cos(t), c.y + rho * std::sin(t)});
  }
  return out;
}

TEST(VoidCornersTest, HexagonalRingGivesSixCornersAtKnownPositions) {
  const Domain domain = Torus();
  const double r = 0.05;
  const Point2 p{0.5, 0.5};
  std::vector<Point2> centers{p};
  for (const Point2& q : HexRing(p, 1.5 * r)) centers.push_back(q);
  const Packing packing = MakePacking(domain, r, centers);
  const auto finder = VoidCornerFinder::Create(domain, r);
  ASSERT_TRUE(finder.ok()) << finder.status();
  const int32_t removed[1] = {0};
  const LocalVoid v = finder->Find(packing, removed);
  EXPECT_EQ(v.removed.size(), 1u);
  EXPECT_EQ(v.remaining.size(), 6u);
  ExpectCorners(v.corners, HexRingCorners(p, r), kTight);
}

TEST(VoidCornersTest, RingAcrossTheTorusSeamIsOnePieceInLocalCoordinates) {
  const Domain domain = Torus();
  const double r = 0.05;
  const Point2 p{0.01, 0.99};
  std::vector<Point2> centers{p};
  for (const Point2& q : HexRing(p, 1.5 * r)) centers.push_back(q);  // Add() wraps them
  const Packing packing = MakePacking(domain, r, centers);
  const auto finder = VoidCornerFinder::Create(domain, r);
  ASSERT_TRUE(finder.ok());
  const int32_t removed[1] = {0};
  const LocalVoid v = finder->Find(packing, removed);
  EXPECT_EQ(v.reference, p);
  // Local coordinates are unwrapped around the reference ...
  ExpectCorners(v.corners, HexRingCorners(p, r), 1e-11);
  // ... and wrap to stored positions in [0, 1)^2.
  for (const Point2& c : v.corners) EXPECT_TRUE(domain.Contains(domain.Wrap(c)));
}

TEST(VoidCornersTest, HexagonalLatticeHoleIsOneCornerAtTheRemovedCentre) {
  const Domain domain = Torus();
  const double r = 0.05;
  const Point2 p{0.3, 0.6};
  std::vector<Point2> centers{p};
  for (const Point2& q : HexRing(p, r)) centers.push_back(q);
  const Packing packing = MakePacking(domain, r, centers);
  const auto finder = VoidCornerFinder::Create(domain, r);
  ASSERT_TRUE(finder.ok());
  const int32_t removed[1] = {0};
  ExpectCorners(finder->Find(packing, removed).corners, {p}, 1e-12);
}

TEST(VoidCornersTest, DiskOnAPolygonEdgeHasCornersOnTheBoundary) {
  const Domain domain = *Domain::FromWkt("POLYGON ((0 0, 1 0, 1 1, 0 1, 0 0))");
  const double r = 0.05;
  const Packing packing = MakePacking(domain, r, {{0.5, 0}, {0.43, 0}, {0.57, 0}, {0.5, 0.07}});
  const auto finder = VoidCornerFinder::Create(domain, r);
  ASSERT_TRUE(finder.ok());
  const int32_t removed[1] = {0};
  const LocalVoid v = finder->Find(packing, removed);
  // Side circles meet the edge y = 0 at 0.48 and 0.52; they cross the top circle at
  // (0.47, 0.03) and (0.53, 0.03) inside p's disk.
  ExpectCorners(v.corners, {{0.48, 0}, {0.52, 0}, {0.47, 0.03}, {0.53, 0.03}}, kTight);
}

TEST(VoidCornersTest, SharpPolygonVertexIsACorner) {
  // A wedge of about 5.7 degrees at (1, 0).
  const Domain domain = *Domain::FromWkt("POLYGON ((0 0, 1 0, 0 0.1, 0 0))");
  const double r = 0.05;
  const Packing packing = MakePacking(domain, r, {{0.97, 0}, {0.9, 0}});
  const auto finder = VoidCornerFinder::Create(domain, r);
  ASSERT_TRUE(finder.ok());
  const int32_t removed[1] = {0};
  const LocalVoid v = finder->Find(packing, removed);
  // q's circle crosses y = 0.1 (1 - x) where 1.01 x^2 - 1.82 x + 0.8175 = 0 (the larger root).
  const double x = (1.82 + std::sqrt(1.82 * 1.82 - 4 * 1.01 * 0.8175)) / (2 * 1.01);
  ExpectCorners(v.corners, {{1, 0}, {0.95, 0}, {x, 0.1 * (1 - x)}}, kTight);
}

TEST(VoidCornersTest, IsolatedDiskVoidIsRepresentedByPointsOfItsCircle) {
  const Domain domain = Torus();
  const double r = 0.1;
  const Packing packing = MakePacking(domain, r, {{0.5, 0.5}});
  const auto finder = VoidCornerFinder::Create(domain, r);
  ASSERT_TRUE(finder.ok());
  const int32_t removed[1] = {0};
  ExpectCorners(finder->Find(packing, removed).corners,
                {{0.6, 0.5}, {0.5, 0.6}, {0.4, 0.5}, {0.5, 0.4}}, kTight);
}

TEST(VoidCornersTest, SmallPolygonInsideOneDiskHasItsVerticesAsCorners) {
  const Domain domain = *Domain::FromWkt("POLYGON ((0 0, 0.05 0, 0.05 0.05, 0 0.05, 0 0))");
  const Packing packing = MakePacking(domain, 0.06, {{0.02, 0.03}});
  const auto finder = VoidCornerFinder::Create(domain, 0.06);
  ASSERT_TRUE(finder.ok());
  const int32_t removed[1] = {0};
  ExpectCorners(finder->Find(packing, removed).corners,
                {{0, 0}, {0.05, 0}, {0.05, 0.05}, {0, 0.05}}, 0);
}

TEST(VoidCornersTest, TwoRemovedDisksShareOneVoid) {
  // Two disks r apart in a ring of neighbours: the corners of the pair's void include points
  // that neither disk's single void has, and none strictly inside a remaining disk.
  const Domain domain = Torus();
  const double r = 0.05;
  std::vector<Point2> centers{{0.5, 0.5}, {0.55, 0.5}};
  for (int k = 0; k < 8; ++k) {
    const double t = k * std::numbers::pi / 4;
    centers.push_back({0.525 + 1.45 * r * std::cos(t), 0.5 + 1.2 * r * std::sin(t)});
  }
  const Packing packing = MakePacking(domain, r, centers);
  const auto finder = VoidCornerFinder::Create(domain, r);
  ASSERT_TRUE(finder.ok());
  const int32_t removed[2] = {0, 1};
  const LocalVoid v = finder->Find(packing, removed);
  EXPECT_EQ(v.remaining.size(), 8u);
  ASSERT_FALSE(v.corners.empty());
  for (const Point2& c : v.corners) {
    EXPECT_TRUE(CoveredBy(c, v.removed[0]) || CoveredBy(c, v.removed[1]));
    for (const LocalDisk& q : v.remaining) EXPECT_FALSE(StrictlyInside(c, q));
  }
  // The pair's void is symmetric about x = 0.525 and y = 0.5.
  for (const Point2& c : v.corners) {
    const Point2 mirror{1.05 - c.x, 1.0 - c.y};
    EXPECT_TRUE(std::any_of(v.corners.begin(), v.corners.end(),
                            [&](Point2 o) { return Distance(o, mirror) < 1e-12; }));
  }
}

TEST(VoidCornersTest, RejectsATorusTooSmallForLocalVoids) {
  const auto finder = VoidCornerFinder::Create(Torus(), 0.2);
  EXPECT_EQ(finder.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(VoidCornerFinder::Create(Torus(), 0).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(VoidCornersTest, CoversVoidOfHexRing) {
  const Domain domain = Torus();
  const double r = 0.05;
  const Point2 p{0.5, 0.5};
  std::vector<Point2> centers{p};
  for (const Point2& q : HexRing(p, 1.5 * r)) centers.push_back(q);
  const Packing packing = MakePacking(domain, r, centers);
  const auto finder = VoidCornerFinder::Create(domain, r);
  ASSERT_TRUE(finder.ok());
  const int32_t removed[1] = {0};
  const LocalVoid v = finder->Find(packing, removed);
  const LocalDisk centre{-1, p, r};
  EXPECT_TRUE(finder->CoversVoid(v, {&centre, 1}, true));
  EXPECT_TRUE(finder->CoversVoid(v, {&centre, 1}, false));
  const LocalDisk off{-1, {p.x + 0.5 * r, p.y}, r};
  EXPECT_FALSE(finder->CoversVoid(v, {&off, 1}, true));
  EXPECT_FALSE(finder->CoversVoid(v, {&off, 1}, false));
  // Two disks that each cover half the corners do not cover the void between them ...
  const double rho = r * (1.5 * std::sqrt(3.0) / 2 - std::sqrt(7.0) / 4);
  const LocalDisk left{-1, {p.x - 0.9 * r, p.y}, r};
  const LocalDisk right{-1, {p.x + 0.9 * r, p.y}, r};
  const LocalDisk pair[2] = {left, right};
  EXPECT_GT(Distance(left.center, {p.x + rho * std::cos(std::numbers::pi / 6), p.y}), r);
  EXPECT_FALSE(finder->CoversVoid(v, pair, true));
  // ... but two overlapping ones do.
  const LocalDisk close[2] = {{-1, {p.x - 0.3 * r, p.y}, r}, {-1, {p.x + 0.3 * r, p.y}, r}};
  EXPECT_TRUE(finder->CoversVoid(v, close, true));
}

double UniformOffset(std::mt19937_64& rng, double r) {
  return r * (static_cast<double>(rng() >> 11) * 0x1.0p-53 - 0.5);
}

// Brute force: sample the void of one disk of an MPS packing finely and compare the corner test
// of CoversVoid with the farthest sampled void point from a candidate centre.
void CheckCoversVoidAgainstSampling(const Domain& domain, double r, uint64_t seed) {
  const SizingFunction sizing = *SizingFunction::Uniform(r)->BindTo(domain);
  auto packing = SampleMaximalPoissonDisks(domain, sizing, seed);
  ASSERT_TRUE(packing.ok()) << packing.status();
  const auto finder = VoidCornerFinder::Create(domain, r);
  ASSERT_TRUE(finder.ok());
  std::mt19937_64 rng(seed);
  int decided = 0, agreed = 0, should_cover = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const auto p = static_cast<int32_t>(rng() % packing->size());
    const int32_t removed[1] = {p};
    const LocalVoid v = finder->Find(*packing, removed);
    const Point2 c = v.removed[0].center;
    // Corners are accepted centres in D.
    for (const Point2& x : v.corners) {
      EXPECT_TRUE(packing->AcceptsCenter(domain.Wrap(x), p));
      EXPECT_TRUE(domain.Contains(domain.Wrap(x)));
    }
    std::vector<Point2> void_points;
    constexpr int kSteps = 120;
    for (int i = 0; i <= kSteps; ++i) {
      for (int j = 0; j <= kSteps; ++j) {
        const Point2 x{c.x - r + 2 * r * i / kSteps, c.y - r + 2 * r * j / kSteps};
        if (SquaredDistance(x, c) > r * r) continue;
        if (!domain.Contains(domain.Wrap(x))) continue;
        bool covered = false;
        for (const LocalDisk& q : v.remaining) covered = covered || CoveredBy(x, q);
        if (!covered) void_points.push_back(x);
      }
    }
    for (int k = 0; k < 5; ++k) {
      const Point2 x{c.x + UniformOffset(rng, r), c.y + UniformOffset(rng, r)};
      double farthest = 0;
      for (const Point2& q : void_points) farthest = std::max(farthest, Distance(q, x));
      const LocalDisk candidate{-1, x, r};
      const bool covers = finder->CoversVoid(v, {&candidate, 1}, true);
      // The sampling resolves distances to about 2 r / kSteps.
      if (farthest > r * 1.01) {
        EXPECT_FALSE(covers) << "seed " << seed << " disk " << p;
        ++decided;
      }
      if (!void_points.empty() && farthest < r * 0.97) {
        // Corners of slivers thinner than the sampling can lie past every sample: count.
        agreed += covers ? 1 : 0;
        ++should_cover;
      }
    }
  }
  EXPECT_GT(decided, 20);
  EXPECT_GT(should_cover, 20);
  EXPECT_GE(agreed, 0.9 * should_cover);
}

// The incremental update after placing a disk at a corner gives the corners a full recomputation
// gives (as sets), on the torus and near polygon boundaries.
void CheckAddRemainingMatchesRecompute(const Domain& domain, double r, uint64_t seed) {
  const SizingFunction sizing = *SizingFunction::Uniform(r)->BindTo(domain);
  auto packing = SampleMaximalPoissonDisks(domain, sizing, seed);
  ASSERT_TRUE(packing.ok());
  const auto finder = VoidCornerFinder::Create(domain, r);
  ASSERT_TRUE(finder.ok());
  std::mt19937_64 rng(seed);
  int updates = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int32_t removed[1] = {static_cast<int32_t>(rng() % packing->size())};
    LocalVoid v = finder->Find(*packing, removed);
    while (!v.corners.empty()) {
      const LocalDisk added{-1, v.corners[rng() % v.corners.size()], r};
      LocalVoid full = v;
      full.remaining.push_back(added);
      finder->ComputeCorners(&full);
      finder->AddRemaining(&v, added);
      ASSERT_EQ(v.corners.size(), full.corners.size()) << "seed " << seed << " trial " << trial;
      for (const Point2& c : full.corners) {
        EXPECT_TRUE(std::any_of(v.corners.begin(), v.corners.end(),
                                [&](Point2 o) { return Distance(o, c) <= r * 1e-12; }));
      }
      ++updates;
    }
  }
  EXPECT_GT(updates, 300);
}

TEST(VoidCornersTest, AddRemainingMatchesRecomputation) {
  CheckAddRemainingMatchesRecompute(Torus(), 0.02, 3);
  CheckAddRemainingMatchesRecompute(FromWktFile("comb.wkt"), 0.02, 4);
  CheckAddRemainingMatchesRecompute(FromWktFile("l_shape_holes.wkt"), 0.02, 5);
}

TEST(VoidCornersTest, CoversVoidAgreesWithSamplingOnTorus) {
  CheckCoversVoidAgainstSampling(Torus(), 0.02, 7);
}

TEST(VoidCornersTest, CoversVoidAgreesWithSamplingOnPolygons) {
  CheckCoversVoidAgainstSampling(FromWktFile("l_shape_holes.wkt"), 0.02, 8);
  CheckCoversVoidAgainstSampling(FromWktFile("comb.wkt"), 0.02, 9);
}

}  // namespace
}  // namespace disktune

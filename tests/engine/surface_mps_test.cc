// The surface sampler and the surface verifier on meshes built here (a cube, an open square
// patch, an icosphere, a torus): every packing verified conflict-free and maximal, the verifier
// checked against brute force, determinism by seed, and the sampler's statistics against plain
// dart throwing with an exact stopping rule (unbiased by construction).
#include "server/engine/sampling/surface_mps.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "gtest/gtest.h"
#include "server/engine/geometry/point_grid3.h"
#include "server/engine/packing/surface_packing_verifier.h"
#include "tests/engine/surface_test_util.h"
#include "tests/engine/welch_t.h"

namespace disktune {
namespace {

struct Case {
  std::string name;
  RawMesh mesh;
  double radius;
};

std::vector<Case> Cases() {
  return {{"cube", CubeMesh(1), 0.1},
          {"patch", SquarePatchMesh(1, 3), 0.07},
          {"sphere", IcosphereMesh(1, 2), 0.15},
          {"torus", TorusMesh(1, 0.4, 24, 12), 0.08},
          {"big triangles", SquarePatchMesh(2, 1), 0.05}};
}

// The largest distance from a fine barycentric grid of every triangle to its nearest centre,
// over r, by brute force; and the smallest pair distance over r.
struct BruteForce {
  double max_gap = 0;
  double min_distance = std::numeric_limits<double>::infinity();
};

BruteForce Brute(const SurfaceMesh& mesh, const SurfacePacking& packing, int n) {
  BruteForce b;
  const std::vector<Point3>& p = packing.centres;
  for (size_t i = 0; i < p.size(); ++i) {
    for (size_t j = i + 1; j < p.size(); ++j) {
      b.min_distance = std::min(b.min_distance, Distance(p[i], p[j]) / packing.radius);
    }
  }
  for (int64_t t = 0; t < mesh.triangle_count(); ++t) {
    const Triangle3 tri = mesh.triangle(t);
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; i + j <= n; ++j) {
        const Point3 x =
            tri.a + (double(i) / n) * (tri.b - tri.a) + (double(j) / n) * (tri.c - tri.a);
        double best = std::numeric_limits<double>::infinity();
        for (const Point3& c : p) best = std::min(best, Distance(x, c));
        b.max_gap = std::max(b.max_gap, best / packing.radius);
      }
    }
  }
  return b;
}

double LongestEdge(const SurfaceMesh& mesh) {
  double longest = 0;
  for (int64_t t = 0; t < mesh.triangle_count(); ++t) {
    const Triangle3 tri = mesh.triangle(t);
    longest =
        std::max({longest, Distance(tri.a, tri.b), Distance(tri.b, tri.c), Distance(tri.c, tri.a)});
  }
  return longest;
}

TEST(SurfaceMpsTest, PackingsAreConflictFreeAndMaximalByTheVerifierAndByBruteForce) {
  for (const Case& c : Cases()) {
    SCOPED_TRACE(c.name);
    const SurfaceMesh mesh = MakeSurface(c.mesh);
    for (const uint64_t seed : {1, 2, 3}) {
      absl::StatusOr<SurfacePacking> packing =
          SampleSurfaceMaximalPoissonDisks(mesh, c.radius, seed);
      ASSERT_TRUE(packing.ok()) << packing.status();
      ASSERT_EQ(packing->centres.size(), packing->triangles.size());
      absl::StatusOr<SurfacePackingStats> stats = VerifySurfacePacking(mesh, *packing);
      ASSERT_TRUE(stats.ok()) << stats.status();
      EXPECT_TRUE(stats->stats.conflict_free);
      EXPECT_TRUE(stats->stats.maximal) << stats->stats.max_gap_ratio;
      EXPECT_GE(stats->stats.min_distance_ratio, 1);
      EXPECT_LE(stats->stats.max_gap_ratio, 1 + 1e-9);
      // About the planar MPS density (curvature and boundary move it a little).
      EXPECT_GT(stats->stats.density, 0.4);
      EXPECT_LT(stats->stats.density, 0.7);
      // Every centre on its triangle.
      for (size_t i = 0; i < packing->centres.size(); ++i) {
        const Triangle3 tri = mesh.triangle(packing->triangles[i]);
        EXPECT_LT(Distance(packing->centres[i], ClosestPointOnTriangle(packing->centres[i], tri)),
                  1e-12);
      }
      // Brute force: the same closest pair; the grid's largest gap at most the verifier's, and
      // within the grid's spacing of it.
      const int n = 24;
      const BruteForce b = Brute(mesh, *packing, n);
      EXPECT_DOUBLE_EQ(b.min_distance, stats->stats.min_distance_ratio);
      EXPECT_LE(b.max_gap, stats->stats.max_gap_ratio + 1e-12);
      EXPECT_GE(b.max_gap, stats->stats.max_gap_ratio - LongestEdge(mesh) / n / c.radius);
    }
  }
}

TEST(SurfaceMpsTest, SameSeedSamePackingOtherSeedOther) {
  const SurfaceMesh mesh = MakeSurface(TorusMesh());
  const SurfacePacking a = *SampleSurfaceMaximalPoissonDisks(mesh, 0.1, 7);
  const SurfacePacking b = *SampleSurfaceMaximalPoissonDisks(mesh, 0.1, 7);
  const SurfacePacking c = *SampleSurfaceMaximalPoissonDisks(mesh, 0.1, 8);
  EXPECT_EQ(a.centres, b.centres);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_NE(a.centres, c.centres);
}

TEST(SurfaceMpsTest, VerifierFindsConflictsAndGaps) {
  const SurfaceMesh mesh = MakeSurface(SquarePatchMesh(1, 2));
  SurfacePacking packing = *SampleSurfaceMaximalPoissonDisks(mesh, 0.1, 4);
  // Remove one centre: a gap opens at its place, larger than r.
  SurfacePacking holed = packing;
  holed.centres.erase(holed.centres.begin() + 10);
  holed.triangles.erase(holed.triangles.begin() + 10);
  const SurfacePackingStats gap = *VerifySurfacePacking(mesh, holed);
  EXPECT_FALSE(gap.stats.maximal);
  EXPECT_GT(gap.stats.max_gap_ratio, 1);
  EXPECT_TRUE(gap.stats.conflict_free);
  EXPECT_LE(Distance(gap.max_gap_point, packing.centres[10]), 0.1 * (1 + 1e-9));
  const BruteForce b = Brute(mesh, holed, 40);
  EXPECT_LE(b.max_gap, gap.stats.max_gap_ratio + 1e-12);
  EXPECT_GE(b.max_gap, gap.stats.max_gap_ratio - 0.5 / 40 / 0.1);
  // A centre added beside another: conflicts, as many as brute force counts.
  SurfacePacking crowded = packing;
  const Point3 added{packing.centres[3].x + 0.002, packing.centres[3].y, 0};
  crowded.centres.push_back(added);
  crowded.triangles.push_back(packing.triangles[3]);
  int64_t expected = 0;
  for (const Point3& c : packing.centres) expected += Distance(c, added) < 0.1 * (1 - 1e-9) ? 1 : 0;
  const SurfacePackingStats conflict = *VerifySurfacePacking(mesh, crowded);
  EXPECT_FALSE(conflict.stats.conflict_free);
  EXPECT_GE(expected, 1);
  EXPECT_EQ(conflict.stats.conflict_count, expected);
  EXPECT_DOUBLE_EQ(conflict.stats.min_distance_ratio, Brute(mesh, crowded, 1).min_distance);
  // No centre at all: nothing covered.
  const SurfacePackingStats empty = *VerifySurfacePacking(mesh, SurfacePacking{0.1, {}, {}, {}});
  EXPECT_FALSE(empty.stats.maximal);
  EXPECT_GE(empty.stats.max_gap_ratio, 2);
  // Inconsistent packings are refused.
  SurfacePacking bad = packing;
  bad.triangles[0] = 99;
  EXPECT_EQ(VerifySurfacePacking(mesh, bad).status().code(), absl::StatusCode::kInvalidArgument);
}

// Cells beyond int64 are clamped, not overflowed: far points share edge cells, and a query near
// them still visits a superset of the points within its radius.
TEST(SurfaceMpsTest, PointGridFarFromTheOriginStillFindsNeighbours) {
  PointGrid3 grid(1);
  const std::vector<Point3> points = {{1e30, 0, 0}, {1e30, 0.5, 0}, {-1e30, 0, 0}, {0, 0, 0}};
  for (size_t i = 0; i < points.size(); ++i) grid.Insert(static_cast<int32_t>(i), points[i]);
  std::vector<int32_t> seen;
  grid.ForEachNear({1e30, 0.25, 0}, 1, [&](int32_t id) { seen.push_back(id); });
  std::sort(seen.begin(), seen.end());
  EXPECT_EQ(seen, (std::vector<int32_t>{0, 1}));
  seen.clear();
  grid.ForEachNear({0, 0.5, 0}, 1, [&](int32_t id) { seen.push_back(id); });
  EXPECT_EQ(seen, (std::vector<int32_t>{3}));
}

TEST(SurfaceMpsTest, RefusesBadRadiiAndTooManyPiecesBeforeWork) {
  const SurfaceMesh mesh = MakeSurface(CubeMesh());
  for (const double r : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    EXPECT_EQ(SampleSurfaceMaximalPoissonDisks(mesh, r, 1).status().code(),
              absl::StatusCode::kInvalidArgument);
  }
  EXPECT_EQ(SampleSurfaceMaximalPoissonDisks(mesh, 1e-5, 1).status().code(),
            absl::StatusCode::kResourceExhausted);
  EXPECT_NEAR(EstimateSurfaceMpsDiskCount(mesh, 0.1), 0.547 * 6 * 4 / (M_PI * 0.01), 1e-9);
}

// --- Unbiasedness ----------------------------------------------------------------------------
// The reference: darts uniform over the surface (a triangle by its area, a point uniform in it),
// covered ones rejected, drawn from a superset of the uncovered part that shrinks as darts miss
// (a fine barycentric split of every triangle, pieces inside one ball dropped), stopped by an
// exact rule: area is left uncovered iff some corner of the uncovered part (a triangle vertex,
// a crossing of a ball with an edge, a crossing of two balls in a triangle's plane, inside the
// triangle) lies strictly inside no other ball.

bool StrictlyInsideOther(Point3 x, const std::vector<Point3>& c, double r, size_t i, size_t j) {
  for (size_t k = 0; k < c.size(); ++k) {
    if (k != i && k != j && SquaredDistance(x, c[k]) < r * r * (1 - 1e-12)) return true;
  }
  return false;
}

bool HasUncoveredArea(const SurfaceMesh& mesh, const std::vector<Point3>& c, double r) {
  constexpr size_t kNone = std::numeric_limits<size_t>::max();
  for (int64_t t = 0; t < mesh.triangle_count(); ++t) {
    const Triangle3 tri = mesh.triangle(t);
    const Point3 corners[3] = {tri.a, tri.b, tri.c};
    for (const Point3& v : corners) {
      if (!StrictlyInsideOther(v, c, r, kNone, kNone)) return true;
    }
    for (int e = 0; e < 3; ++e) {
      const Point3 u = corners[e], w = corners[(e + 1) % 3];
      for (size_t i = 0; i < c.size(); ++i) {
        // |u + s (w - u) - c|^2 = r^2.
        const Vector3 d = w - u, f = u - c[i];
        const double A = Dot(d, d), B = 2 * Dot(f, d), C = Dot(f, f) - r * r;
        const double disc = B * B - 4 * A * C;
        if (disc < 0) continue;
        for (const double s :
             {(-B - std::sqrt(disc)) / (2 * A), (-B + std::sqrt(disc)) / (2 * A)}) {
          if (s < 0 || s > 1) continue;
          if (!StrictlyInsideOther(u + s * d, c, r, i, kNone)) return true;
        }
      }
    }
    const Vector3 normal0 = Cross(tri.b - tri.a, tri.c - tri.a);
    const Vector3 normal = (1 / Length(normal0)) * normal0;
    auto inside = [&](Point3 x) {
      for (int e = 0; e < 3; ++e) {
        if (Dot(Cross(corners[(e + 1) % 3] - corners[e], x - corners[e]), normal) < 0) return false;
      }
      return true;
    };
    for (size_t i = 0; i < c.size(); ++i) {
      const double di = Dot(c[i] - tri.a, normal);
      if (std::abs(di) >= r) continue;
      const Point3 ci = c[i] + (-di) * normal;
      const double ri2 = r * r - di * di;
      for (size_t j = i + 1; j < c.size(); ++j) {
        const double dj = Dot(c[j] - tri.a, normal);
        if (std::abs(dj) >= r) continue;
        const Point3 cj = c[j] + (-dj) * normal;
        const double rj2 = r * r - dj * dj;
        const double d2 = SquaredDistance(ci, cj);
        const double d = std::sqrt(d2);
        if (d == 0 || d >= std::sqrt(ri2) + std::sqrt(rj2) ||
            d <= std::abs(std::sqrt(ri2) - std::sqrt(rj2))) {
          continue;
        }
        const double a = (ri2 - rj2 + d2) / (2 * d);
        const double h = std::sqrt(std::max(0.0, ri2 - a * a));
        const Vector3 ex = (1 / d) * (cj - ci);
        const Vector3 ey = Cross(normal, ex);
        for (const double sign : {1.0, -1.0}) {
          const Point3 x = ci + a * ex + (sign * h) * ey;
          if (inside(x) && !StrictlyInsideOther(x, c, r, i, j)) return true;
        }
      }
    }
  }
  return false;
}

std::vector<Point3> ReferenceDartThrowing(const SurfaceMesh& mesh, double r, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Triangle3> pieces;
  for (int64_t t = 0; t < mesh.triangle_count(); ++t) pieces.push_back(mesh.triangle(t));
  std::vector<Point3> c;
  auto inside_one_ball = [&](const Triangle3& t) {
    return std::any_of(c.begin(), c.end(), [&](Point3 p) {
      return SquaredDistance(t.a, p) <= r * r && SquaredDistance(t.b, p) <= r * r &&
             SquaredDistance(t.c, p) <= r * r;
    });
  };
  int64_t misses = 0;
  std::vector<double> cumulative;
  auto rebuild = [&] {
    cumulative.clear();
    double total = 0;
    for (const Triangle3& t : pieces) cumulative.push_back(total += t.Area());
  };
  rebuild();
  while (true) {
    const double pick = u(rng) * cumulative.back();
    const size_t k =
        std::min(pieces.size() - 1,
                 static_cast<size_t>(std::upper_bound(cumulative.begin(), cumulative.end(), pick) -
                                     cumulative.begin()));
    double s = u(rng), v = u(rng);
    if (s + v > 1) s = 1 - s, v = 1 - v;  // the reflection rule, not the sampler's square root
    const Triangle3& t = pieces[k];
    const Point3 x = t.a + s * (t.b - t.a) + v * (t.c - t.a);
    const bool covered =
        std::any_of(c.begin(), c.end(), [&](Point3 p) { return SquaredDistance(x, p) < r * r; });
    if (!covered) {
      c.push_back(x);
      misses = 0;
    } else if (++misses >= std::max<int64_t>(500, 10 * static_cast<int64_t>(pieces.size()))) {
      if (!HasUncoveredArea(mesh, c, r)) return c;
      std::vector<Triangle3> next;
      for (const Triangle3& p : pieces) {
        const Point3 ab = Midpoint(p.a, p.b), bc = Midpoint(p.b, p.c), ca = Midpoint(p.c, p.a);
        for (const Triangle3& child : {Triangle3{p.a, ab, ca}, Triangle3{ab, p.b, bc},
                                       Triangle3{ca, bc, p.c}, Triangle3{ab, bc, ca}}) {
          if (!inside_one_ball(child)) next.push_back(child);
        }
      }
      pieces = std::move(next);
      rebuild();
      misses = 0;
    }
  }
}

struct Statistics {
  double count = 0;
  double mean_nn = 0;
};

Statistics Measure(const std::vector<Point3>& c, double r) {
  double sum = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (size_t j = 0; j < c.size(); ++j) {
      if (j != i) best = std::min(best, SquaredDistance(c[i], c[j]));
    }
    sum += std::sqrt(best) / r;
  }
  return {static_cast<double>(c.size()), sum / static_cast<double>(c.size())};
}

TEST(SurfaceMpsTest, MatchesUnbiasedReferenceDartThrowing) {
  constexpr int kSeeds = 200;
  for (const Case& c :
       {Case{"cube", CubeMesh(1), 0.25}, Case{"patch", SquarePatchMesh(1, 2), 0.15},
        Case{"sphere", IcosphereMesh(1, 1), 0.3}, Case{"torus", TorusMesh(1, 0.4, 16, 8), 0.2}}) {
    SCOPED_TRACE(c.name);
    const SurfaceMesh mesh = MakeSurface(c.mesh);
    std::vector<double> mps_count, mps_nn, ref_count, ref_nn;
    for (int seed = 1; seed <= kSeeds; ++seed) {
      const SurfacePacking packing = *SampleSurfaceMaximalPoissonDisks(mesh, c.radius, 100 + seed);
      const Statistics m = Measure(packing.centres, c.radius);
      mps_count.push_back(m.count);
      mps_nn.push_back(m.mean_nn);
      const std::vector<Point3> ref = ReferenceDartThrowing(mesh, c.radius, 7000 + seed);
      ASSERT_FALSE(HasUncoveredArea(mesh, packing.centres, c.radius));
      const Statistics f = Measure(ref, c.radius);
      ref_count.push_back(f.count);
      ref_nn.push_back(f.mean_nn);
    }
    // Same process: |t| < 4 fails by chance about once in 15,000 runs (the seeds are fixed).
    EXPECT_LT(std::abs(WelchT(mps_count, ref_count)), 4);
    EXPECT_LT(std::abs(WelchT(mps_nn, ref_nn)), 4);
  }
}

}  // namespace
}  // namespace disktune

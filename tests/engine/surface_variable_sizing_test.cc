// Variable sizing on surface domains (issue 13, per-vertex radii): the sizing's validation, the
// variable surface sampler checked by the power-diagram verifier and by brute force (conflicts
// min(r_i, r_j), coverage min_i |x - p_i| / r_i <= 1) over several seeds on a sphere, a torus
// and the elephant, its statistics against plain dart throwing (150 seeds), determinism by seed,
// the verifier catching a hole and a conflict, and the restricted Delaunay mesh of a variable
// packing.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "server/engine/domain/surface_sizing.h"
#include "server/engine/mesh/restricted_delaunay_mesh.h"
#include "server/engine/nonobtuse/surface_density_tuner.h"
#include "server/engine/nonobtuse/surface_non_obtuse_tuner.h"
#include "server/engine/packing/surface_packing_verifier.h"
#include "server/engine/sampling/surface_mps.h"
#include "tests/engine/surface_model_test_util.h"
#include "tests/engine/surface_test_util.h"
#include "tests/engine/welch_t.h"

namespace disktune {
namespace {

// r(v) = r0 (1 + k (z - zmin) / (zmax - zmin)): 1-Lipschitz when r0 k <= zmax - zmin.
std::vector<double> HeightRadii(const SurfaceMesh& mesh, double r0, double k) {
  const Box3& box = mesh.bounding_box();
  std::vector<double> radii;
  for (const Point3& v : mesh.vertices()) {
    radii.push_back(r0 * (1 + k * (v.z - box.lo.z) / (box.hi.z - box.lo.z)));
  }
  return radii;
}

SurfaceSizing MakeSizing(const SurfaceMesh& mesh, std::vector<double> radii) {
  absl::StatusOr<SurfaceSizing> sizing = SurfaceSizing::Create(mesh, std::move(radii));
  if (!sizing.ok()) {
    ADD_FAILURE() << sizing.status();
    std::abort();
  }
  return *std::move(sizing);
}

struct Brute {
  double min_distance = std::numeric_limits<double>::infinity();  // over min(r_i, r_j)
  double max_gap = 0;                                             // min_i |x - p_i| / r_i
  int64_t conflicts = 0;
};

Brute BruteForce(const SurfaceMesh& mesh, const SurfacePacking& packing, int n) {
  Brute b;
  const std::vector<Point3>& p = packing.centres;
  for (size_t i = 0; i < p.size(); ++i) {
    for (size_t j = i + 1; j < p.size(); ++j) {
      const double smaller = std::min(packing.radii[i], packing.radii[j]);
      const double d = Distance(p[i], p[j]);
      b.min_distance = std::min(b.min_distance, d / smaller);
      if (d < smaller * (1 - 1e-9)) ++b.conflicts;
    }
  }
  for (int64_t t = 0; t < mesh.triangle_count(); ++t) {
    const Triangle3 tri = mesh.triangle(t);
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; i + j <= n; ++j) {
        const Point3 x =
            tri.a + (double(i) / n) * (tri.b - tri.a) + (double(j) / n) * (tri.c - tri.a);
        double best = std::numeric_limits<double>::infinity();
        for (size_t k = 0; k < p.size(); ++k) {
          best = std::min(best, Distance(x, p[k]) / packing.radii[k]);
        }
        b.max_gap = std::max(b.max_gap, best);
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

TEST(SurfaceSizingTest, InterpolatesBarycentricallyAndReportsItsExtremes) {
  const SurfaceMesh mesh = MakeSurface(SquarePatchMesh(1, 1));  // (0,0) (1,0) (0,1) (1,1)
  const SurfaceSizing sizing = MakeSizing(mesh, {0.1, 0.3, 0.2, 0.4});
  EXPECT_DOUBLE_EQ(sizing.min_radius(), 0.1);
  EXPECT_DOUBLE_EQ(sizing.max_radius(), 0.4);
  // Triangle 0 is (0, 1, 3): its corners, then its centroid.
  EXPECT_DOUBLE_EQ(sizing.RadiusAt(0, {0, 0, 0}), 0.1);
  EXPECT_DOUBLE_EQ(sizing.RadiusAt(0, {1, 0, 0}), 0.3);
  EXPECT_DOUBLE_EQ(sizing.RadiusAt(0, {1, 1, 0}), 0.4);
  EXPECT_NEAR(sizing.RadiusAt(0, {2.0 / 3, 1.0 / 3, 0}), (0.1 + 0.3 + 0.4) / 3, 1e-15);
  // Off the plane: projected.
  EXPECT_NEAR(sizing.RadiusAt(0, {2.0 / 3, 1.0 / 3, 5}), (0.1 + 0.3 + 0.4) / 3, 1e-15);
  // A gradient exactly 1 long is fine (r = x + 0.1 on the unit square).
  EXPECT_TRUE(SurfaceSizing::Create(mesh, {0.1, 1.1, 0.1, 1.1}).ok());
  EXPECT_DOUBLE_EQ(LinearGradientLength(mesh.triangle(0), 0.1, 1.1, 1.1), 1);
}

TEST(SurfaceSizingTest, RefusesBadSizingsSayingWhere) {
  const SurfaceMesh mesh = MakeSurface(SquarePatchMesh(1, 1));
  const auto error = [&](std::vector<double> radii) {
    absl::StatusOr<SurfaceSizing> s = SurfaceSizing::Create(mesh, std::move(radii));
    EXPECT_FALSE(s.ok());
    EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument);
    return std::string(s.status().message());
  };
  EXPECT_NE(error({0.1, 0.1, 0.1}).find("one per mesh vertex (4)"), std::string::npos);
  EXPECT_NE(error({0.1, 0.1, 0.1, 0.1, 0.1}).find("5 radii"), std::string::npos);
  EXPECT_NE(error({0.1, std::nan(""), 0.1, 0.1}).find("vertex 1"), std::string::npos);
  EXPECT_NE(error({0.1, 0.1, std::numeric_limits<double>::infinity(), 0.1}).find("vertex 2"),
            std::string::npos);
  EXPECT_NE(error({0.1, 0.1, 0.1, 0}).find("vertex 3"), std::string::npos);
  EXPECT_NE(error({-0.1, 0.1, 0.1, 0.1}).find("vertex 0"), std::string::npos);
  EXPECT_NE(error({0.1, 0.1, 0.1, 1e101}).find("vertex 3"), std::string::npos);
  // Steeper than 1-Lipschitz: 1.5 over a unit edge. Triangle 0 is (0, 1, 3).
  const std::string steep = error({0.1, 1.6, 0.1, 0.1});
  EXPECT_NE(steep.find("triangle 0 (0, 1, 3)"), std::string::npos) << steep;
  EXPECT_NE(steep.find("1-Lipschitz"), std::string::npos) << steep;
  // Only the second triangle (0, 3, 2) steep.
  EXPECT_NE(error({0.1, 0.1, 1.3, 0.1}).find("triangle 1 (0, 3, 2)"), std::string::npos);
}

struct Case {
  std::string name;
  SurfaceMesh mesh;
  std::vector<double> radii;
  int brute_grid;
};

std::vector<Case> Cases() {
  std::vector<Case> cases;
  {
    SurfaceMesh sphere = MakeSurface(IcosphereMesh(1, 2));
    std::vector<double> mild = HeightRadii(sphere, 0.12, 0.5);
    std::vector<double> strong = HeightRadii(sphere, 0.08, 4);  // 0.08 to 0.4, gradient <= 0.16
    cases.push_back({"sphere mild", sphere, std::move(mild), 12});
    cases.push_back({"sphere strong", sphere, std::move(strong), 12});
  }
  {
    SurfaceMesh torus = MakeSurface(TorusMesh(1, 0.4, 24, 12));
    std::vector<double> radii;
    for (const Point3& v : torus.vertices()) radii.push_back(0.05 + 0.04 * (v.x + 1.4) / 2.8);
    cases.push_back({"torus", torus, std::move(radii), 8});
  }
  return cases;
}

void ExpectGoodVariablePacking(const SurfaceMesh& mesh, const SurfaceSizing& sizing,
                               const SurfacePacking& packing, int brute_grid) {
  ASSERT_EQ(packing.centres.size(), packing.triangles.size());
  ASSERT_EQ(packing.centres.size(), packing.radii.size());
  ASSERT_FALSE(packing.centres.empty());
  EXPECT_EQ(packing.radius, *std::min_element(packing.radii.begin(), packing.radii.end()));
  for (size_t i = 0; i < packing.centres.size(); ++i) {
    const Triangle3 tri = mesh.triangle(packing.triangles[i]);
    EXPECT_LT(Distance(packing.centres[i], ClosestPointOnTriangle(packing.centres[i], tri)), 1e-12);
    EXPECT_EQ(packing.radii[i], sizing.RadiusAt(packing.triangles[i], packing.centres[i]));
  }
  absl::StatusOr<SurfacePackingStats> stats = VerifySurfacePacking(mesh, packing);
  ASSERT_TRUE(stats.ok()) << stats.status();
  EXPECT_TRUE(stats->stats.conflict_free);
  EXPECT_TRUE(stats->stats.maximal) << stats->stats.max_gap_ratio;
  EXPECT_GE(stats->stats.min_distance_ratio, 1);
  EXPECT_LE(stats->stats.max_gap_ratio, 1 + 1e-9);
  EXPECT_GT(stats->stats.density, 0.35);
  EXPECT_LT(stats->stats.density, 0.8);
  double square_sum = 0;
  for (const double r : packing.radii) square_sum += r * r;
  EXPECT_NEAR(stats->stats.density, std::numbers::pi * square_sum / 4 / mesh.area(), 1e-12);
  // Brute force over every pair and a fine grid of every triangle.
  const Brute b = BruteForce(mesh, packing, brute_grid);
  EXPECT_EQ(b.conflicts, 0);
  EXPECT_DOUBLE_EQ(b.min_distance, stats->stats.min_distance_ratio);
  // The verifier's ratio is taken at points of S (the power-diagram vertices), so the grid comes
  // within its spacing of it; both within 1 + eps.
  EXPECT_LE(b.max_gap, 1 + 1e-9);
  EXPECT_GE(b.max_gap,
            stats->stats.max_gap_ratio - LongestEdge(mesh) / brute_grid / sizing.min_radius());
}

TEST(SurfaceVariableMpsTest, ConflictFreeAndMaximalByTheVerifierAndByBruteForce) {
  for (const Case& c : Cases()) {
    SCOPED_TRACE(c.name);
    const SurfaceSizing sizing = MakeSizing(c.mesh, c.radii);
    for (const uint64_t seed : {1, 2, 3, 4}) {
      SCOPED_TRACE(seed);
      absl::StatusOr<SurfacePacking> packing = SampleSurfaceMaximalPoissonDisks(sizing, seed);
      ASSERT_TRUE(packing.ok()) << packing.status();
      ExpectGoodVariablePacking(c.mesh, sizing, *packing, c.brute_grid);
      // Larger disks where the radius is larger: the count within 30 % of the estimate.
      EXPECT_NEAR(static_cast<double>(packing->centres.size()), EstimateSurfaceMpsDiskCount(sizing),
                  0.3 * EstimateSurfaceMpsDiskCount(sizing));
    }
  }
}

TEST(SurfaceVariableMpsTest, ElephantConflictFreeAndMaximal) {
  const SurfaceMesh mesh = ReadModel("elephant.off");
  const Box3& box = mesh.bounding_box();
  const double r0 = 0.02 * box.Diagonal();
  const SurfaceSizing sizing = MakeSizing(mesh, HeightRadii(mesh, r0, 0.5));
  for (const uint64_t seed : {1, 2, 3}) {
    SCOPED_TRACE(seed);
    absl::StatusOr<SurfacePacking> packing = SampleSurfaceMaximalPoissonDisks(sizing, seed);
    ASSERT_TRUE(packing.ok()) << packing.status();
    ExpectGoodVariablePacking(mesh, sizing, *packing, 3);
  }
}

// Plain dart throwing with variable radii, unbiased by construction: darts uniform over the
// pieces (the input triangles, split in four when darts keep missing, the children inside one
// disk dropped: covered, so the darts stay uniform over the uncovered part), kept when no disk
// holds them, with r(x); it stops when the verifier (exact in its verdict) finds S covered.
SurfacePacking ReferenceDartThrowing(const SurfaceSizing& sizing, uint64_t seed) {
  const SurfaceMesh& mesh = sizing.mesh();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<std::pair<Triangle3, int32_t>> pieces;
  for (int64_t t = 0; t < mesh.triangle_count(); ++t) {
    pieces.emplace_back(mesh.triangle(t), static_cast<int32_t>(t));
  }
  SurfacePacking packing;
  const auto covered_by = [&](Point3 x, size_t k) {
    return SquaredDistance(x, packing.centres[k]) < packing.radii[k] * packing.radii[k];
  };
  const auto inside_one_ball = [&](const Triangle3& t) {
    for (size_t k = 0; k < packing.centres.size(); ++k) {
      const double r2 = packing.radii[k] * packing.radii[k];
      const Point3 p = packing.centres[k];
      if (SquaredDistance(t.a, p) <= r2 && SquaredDistance(t.b, p) <= r2 &&
          SquaredDistance(t.c, p) <= r2) {
        return true;
      }
    }
    return false;
  };
  std::vector<double> cumulative;
  const auto rebuild = [&] {
    cumulative.clear();
    double total = 0;
    for (const auto& piece : pieces) cumulative.push_back(total += piece.first.Area());
  };
  rebuild();
  int64_t misses = 0;
  while (true) {
    const double pick = u(rng) * cumulative.back();
    const size_t k =
        std::min(pieces.size() - 1,
                 static_cast<size_t>(std::upper_bound(cumulative.begin(), cumulative.end(), pick) -
                                     cumulative.begin()));
    double s = u(rng), v = u(rng);
    if (s + v > 1) s = 1 - s, v = 1 - v;  // the reflection rule, not the sampler's square root
    const Triangle3& t = pieces[k].first;
    const Point3 x = t.a + s * (t.b - t.a) + v * (t.c - t.a);
    bool covered = false;
    for (size_t j = 0; j < packing.centres.size() && !covered; ++j) covered = covered_by(x, j);
    if (!covered) {
      packing.centres.push_back(x);
      packing.triangles.push_back(pieces[k].second);
      packing.radii.push_back(sizing.RadiusAt(pieces[k].second, x));
      misses = 0;
      continue;
    }
    if (++misses < std::max<int64_t>(500, 10 * static_cast<int64_t>(pieces.size()))) continue;
    packing.radius = *std::min_element(packing.radii.begin(), packing.radii.end());
    if (VerifySurfacePacking(mesh, packing)->stats.maximal) return packing;
    std::vector<std::pair<Triangle3, int32_t>> next;
    for (const auto& [p, source] : pieces) {
      const Point3 ab = Midpoint(p.a, p.b), bc = Midpoint(p.b, p.c), ca = Midpoint(p.c, p.a);
      for (const Triangle3& child : {Triangle3{p.a, ab, ca}, Triangle3{ab, p.b, bc},
                                     Triangle3{ca, bc, p.c}, Triangle3{ab, bc, ca}}) {
        if (!inside_one_ball(child)) next.emplace_back(child, source);
      }
    }
    pieces = std::move(next);
    rebuild();
    misses = 0;
  }
}

// Disk count and mean nearest-neighbour distance over its own radius.
std::pair<double, double> Measure(const SurfacePacking& packing) {
  const std::vector<Point3>& c = packing.centres;
  double sum = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (size_t j = 0; j < c.size(); ++j) {
      if (j != i) best = std::min(best, SquaredDistance(c[i], c[j]));
    }
    sum += std::sqrt(best) / packing.radii[i];
  }
  return {static_cast<double>(c.size()), sum / static_cast<double>(c.size())};
}

TEST(SurfaceVariableMpsTest, MatchesUnbiasedReferenceDartThrowing) {
  constexpr int kSeeds = 150;
  const SurfaceMesh sphere = MakeSurface(IcosphereMesh(1, 1));
  const SurfaceMesh torus = MakeSurface(TorusMesh(1, 0.4, 16, 8));
  std::vector<double> torus_radii;
  for (const Point3& v : torus.vertices()) torus_radii.push_back(0.15 + 0.15 * (v.x + 1.4) / 2.8);
  const std::vector<std::pair<const SurfaceMesh*, std::vector<double>>> cases = {
      {&sphere, HeightRadii(sphere, 0.2, 1.5)}, {&torus, torus_radii}};
  for (const auto& [mesh, radii] : cases) {
    const SurfaceSizing sizing = MakeSizing(*mesh, radii);
    std::vector<double> mps_count, mps_nn, ref_count, ref_nn;
    for (int seed = 1; seed <= kSeeds; ++seed) {
      const auto [count, nn] = Measure(*SampleSurfaceMaximalPoissonDisks(sizing, 100 + seed));
      mps_count.push_back(count);
      mps_nn.push_back(nn);
      const auto [ref_c, ref_n] = Measure(ReferenceDartThrowing(sizing, 7000 + seed));
      ref_count.push_back(ref_c);
      ref_nn.push_back(ref_n);
    }
    // Same process: |t| < 4 fails by chance about once in 15,000 runs (the seeds are fixed).
    EXPECT_LT(std::abs(WelchT(mps_count, ref_count)), 4);
    EXPECT_LT(std::abs(WelchT(mps_nn, ref_nn)), 4);
  }
}

TEST(SurfaceVariableMpsTest, SameSeedSamePackingOtherSeedOther) {
  const SurfaceMesh mesh = MakeSurface(TorusMesh());
  std::vector<double> radii;
  for (const Point3& v : mesh.vertices()) radii.push_back(0.08 + 0.04 * (v.z + 0.4));
  const SurfaceSizing sizing = MakeSizing(mesh, radii);
  const SurfacePacking a = *SampleSurfaceMaximalPoissonDisks(sizing, 7);
  const SurfacePacking b = *SampleSurfaceMaximalPoissonDisks(sizing, 7);
  const SurfacePacking c = *SampleSurfaceMaximalPoissonDisks(sizing, 8);
  EXPECT_EQ(a.centres, b.centres);
  EXPECT_EQ(a.radii, b.radii);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_NE(a.centres, c.centres);
}

TEST(SurfaceVariableMpsTest, UniformRadiiGiveAMaximalPackingOfThatRadius) {
  const SurfaceMesh mesh = MakeSurface(IcosphereMesh(1, 2));
  const SurfaceSizing sizing = MakeSizing(mesh, std::vector<double>(mesh.vertices().size(), 0.15));
  const SurfacePacking packing = *SampleSurfaceMaximalPoissonDisks(sizing, 3);
  for (const double r : packing.radii) EXPECT_EQ(r, 0.15);
  ExpectGoodVariablePacking(mesh, sizing, packing, 12);
}

TEST(SurfaceVariableVerifierTest, FindsAHoleAndAConflictAsBruteForceDoes) {
  const SurfaceMesh mesh = MakeSurface(IcosphereMesh(1, 2));
  const SurfaceSizing sizing = MakeSizing(mesh, HeightRadii(mesh, 0.08, 4));
  const SurfacePacking packing = *SampleSurfaceMaximalPoissonDisks(sizing, 5);
  // Without the largest disk: a hole.
  SurfacePacking holed = packing;
  const auto largest = static_cast<size_t>(
      std::max_element(holed.radii.begin(), holed.radii.end()) - holed.radii.begin());
  holed.centres.erase(holed.centres.begin() + static_cast<std::ptrdiff_t>(largest));
  holed.triangles.erase(holed.triangles.begin() + static_cast<std::ptrdiff_t>(largest));
  holed.radii.erase(holed.radii.begin() + static_cast<std::ptrdiff_t>(largest));
  const SurfacePackingStats h = *VerifySurfacePacking(mesh, holed);
  const Brute bh = BruteForce(mesh, holed, 12);
  EXPECT_FALSE(h.stats.maximal);
  EXPECT_GT(h.stats.max_gap_ratio, 1 + 1e-9);
  EXPECT_GT(bh.max_gap, 1 + 1e-9);
  EXPECT_TRUE(h.stats.conflict_free);
  // A centre put at 0.9 min(r_i, r_j) of another: a conflict.
  SurfacePacking crowded = packing;
  const Point3 c0 = crowded.centres[0];
  const Point3 c1 = crowded.centres[1];
  crowded.centres[1] =
      c0 + (0.9 * std::min(crowded.radii[0], crowded.radii[1]) / Distance(c0, c1)) * (c1 - c0);
  const SurfacePackingStats k = *VerifySurfacePacking(mesh, crowded);
  EXPECT_FALSE(k.stats.conflict_free);
  EXPECT_EQ(k.stats.conflict_count, BruteForce(mesh, crowded, 1).conflicts);
  EXPECT_NEAR(k.stats.min_distance_ratio, 0.9, 1e-9);
  // Radii and centres differing in number: refused.
  SurfacePacking bad = packing;
  bad.radii.pop_back();
  EXPECT_EQ(VerifySurfacePacking(mesh, bad).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(SurfaceVariableMeshTest, RestrictedDelaunayMeshOfAVariablePacking) {
  const SurfaceMesh sphere = MakeSurface(IcosphereMesh(1, 3));
  const SurfaceMesh torus = MakeSurface(TorusMesh(1, 0.4, 48, 24));
  std::vector<double> torus_radii;
  for (const Point3& v : torus.vertices()) torus_radii.push_back(0.05 + 0.03 * (v.x + 1.4) / 2.8);
  const std::vector<std::pair<const SurfaceMesh*, std::vector<double>>> cases = {
      {&sphere, HeightRadii(sphere, 0.07, 1)}, {&torus, torus_radii}};
  for (const auto& [mesh, radii] : cases) {
    const SurfaceSizing sizing = MakeSizing(*mesh, radii);
    for (const uint64_t seed : {1, 2, 3}) {
      SCOPED_TRACE(seed);
      const SurfacePacking packing = *SampleSurfaceMaximalPoissonDisks(sizing, seed);
      absl::StatusOr<SurfaceTriangleMesh> rdt = RestrictedDelaunayMesh(*mesh, packing);
      ASSERT_TRUE(rdt.ok()) << rdt.status();
      EXPECT_EQ(rdt->euler_characteristic, mesh->euler_characteristic());
      EXPECT_EQ(rdt->boundary_edge_count, 0);
      EXPECT_EQ(
          static_cast<int64_t>(rdt->triangles.size()),
          2 * static_cast<int64_t>(packing.centres.size()) - 2 * mesh->euler_characteristic());
      const MeshQuality q = SurfaceMeshQuality(*rdt, packing.radius);
      EXPECT_GT(q.min_angle_deg, 10);
      EXPECT_LT(q.max_angle_deg, 150);
    }
  }
}

// The mesh-only overloads refuse a variable packing: it is tuned with its sizing
// (surface_variable_tuning_test.cc).
TEST(SurfaceVariableTuningTest, TunersRefuseAVariablePackingWithoutItsSizing) {
  const SurfaceMesh mesh = MakeSurface(IcosphereMesh(1, 2));
  const SurfaceSizing sizing = MakeSizing(mesh, HeightRadii(mesh, 0.12, 0.5));
  const SurfacePacking packing = *SampleSurfaceMaximalPoissonDisks(sizing, 1);
  const absl::Status non_obtuse =
      SurfaceNonObtuseTuner::Create(mesh, packing, NonObtuseOptions{}).status();
  EXPECT_EQ(non_obtuse.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(non_obtuse.message().find("tuned with its sizing"), std::string::npos);
  TuningOptions density;
  density.target_density = 0.6;
  EXPECT_EQ(SurfaceDensityTuner::Create(mesh, packing, density).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(SurfaceNonObtuseTuner::Create(sizing, packing, NonObtuseOptions{}).ok());
}

}  // namespace
}  // namespace disktune

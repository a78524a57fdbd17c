// Randomness figures on surfaces (issue 13, Analyze on surface sessions): g(r) with 3D distances
// is 0 below the conflict distance and about 1 far away for MPS on a sphere and a torus (several
// seeds), about 1 everywhere for uniform random points, counts only inner centres on an open
// surface, and refuses bad options; the local |psi6| in the tangent planes equals the planar one
// for a jittered lattice on a tilted plane and lies between a lattice's and random points' for MPS.
#include "server/engine/analysis/surface_analysis.h"

#include <atomic>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "server/engine/analysis/spectral_analysis.h"
#include "server/engine/domain/domain.h"
#include "server/engine/packing/packing.h"
#include "server/engine/sampling/surface_mps.h"
#include "tests/engine/surface_test_util.h"

namespace disktune {
namespace {

double RadiusFor(const SurfaceMesh& mesh, double disks) {
  const double r0 = 0.01 * mesh.bounding_box().Diagonal();
  return r0 * std::sqrt(EstimateSurfaceMpsDiskCount(mesh, r0) / disks);
}

// Uniform random points of the mesh (area-weighted triangles, uniform in each).
SurfacePacking RandomPoints(const SurfaceMesh& mesh, int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<double> areas;
  for (int64_t t = 0; t < mesh.triangle_count(); ++t) areas.push_back(mesh.triangle_area(t));
  std::discrete_distribution<int32_t> pick(areas.begin(), areas.end());
  std::uniform_real_distribution<double> u(0, 1);
  SurfacePacking packing;
  packing.radius = 1e-9;
  for (int i = 0; i < n; ++i) {
    const int32_t t = pick(rng);
    const Triangle3 tri = mesh.triangle(t);
    double a = u(rng), b = u(rng);
    if (a + b > 1) a = 1 - a, b = 1 - b;
    packing.centres.push_back(tri.a + (a * (tri.b - tri.a) + b * (tri.c - tri.a)));
    packing.triangles.push_back(t);
  }
  return packing;
}

double MeanOver(const RadialDistribution& g, double lo, double hi) {
  double sum = 0;
  int count = 0;
  for (size_t k = 0; k < g.distance.size(); ++k) {
    if (g.distance[k] >= lo && g.distance[k] < hi) sum += g.value[k], ++count;
  }
  return count > 0 ? sum / count : NAN;
}

void ExpectMpsShape(const std::string& name, const SurfaceMesh& mesh) {
  const double r = RadiusFor(mesh, 4000);
  for (const uint64_t seed : {1, 2, 3}) {
    SCOPED_TRACE(absl::StrCat(name, " seed ", seed));
    absl::StatusOr<SurfacePacking> packing = SampleSurfaceMaximalPoissonDisks(mesh, r, seed);
    ASSERT_TRUE(packing.ok()) << packing.status();
    RadialDistributionOptions options;
    options.bins = 80;
    absl::StatusOr<RadialDistribution> g =
        ComputeSurfaceRadialDistribution(mesh, *packing, options);
    ASSERT_TRUE(g.ok()) << g.status();
    EXPECT_EQ(g->reference_count, static_cast<int64_t>(packing->centres.size()));  // closed
    const double conflict = r / g->hex_spacing;
    const double width = options.max_distance / options.bins;
    int zero_bins = 0;
    for (size_t k = 0; k < g->distance.size(); ++k) {
      // Conflict-free: no pair closer than r, so every bin wholly below r is empty.
      if (g->distance[k] + width / 2 <= conflict) {
        EXPECT_EQ(g->value[k], 0) << "bin " << k;
        ++zero_bins;
      }
    }
    EXPECT_GT(zero_bins, 10);
    // The first peak just past r, then about 1 far away.
    EXPECT_GT(MeanOver(*g, conflict, conflict + 0.3), 1.2);
    EXPECT_NEAR(MeanOver(*g, 2.5, 4), 1, 0.08);
  }
}

TEST(SurfaceRadialDistributionTest, MpsOnASphere) {
  ExpectMpsShape("sphere", MakeSurface(IcosphereMesh(1, 3)));
}

TEST(SurfaceRadialDistributionTest, MpsOnATorus) {
  ExpectMpsShape("torus", MakeSurface(TorusMesh(1, 0.4, 48, 24)));
}

// Uncorrelated points: g about 1 at every distance (the flat annulus normalisation, exact on
// the sphere up to the mesh's faceting).
TEST(SurfaceRadialDistributionTest, UniformPointsGiveOne) {
  const SurfaceMesh sphere = MakeSurface(IcosphereMesh(1, 3));
  for (const uint64_t seed : {4, 5}) {
    SCOPED_TRACE(seed);
    RadialDistributionOptions options;
    options.bins = 8;
    absl::StatusOr<RadialDistribution> g =
        ComputeSurfaceRadialDistribution(sphere, RandomPoints(sphere, 6000, seed), options);
    ASSERT_TRUE(g.ok()) << g.status();
    for (size_t k = 1; k < g->value.size(); ++k) {
      EXPECT_NEAR(g->value[k], 1, 0.1) << "bin " << k;
    }
  }
}

// An open square patch: the border estimator keeps the centres 4 d_hex from the boundary, and
// far from the boundary is still about 1.
TEST(SurfaceRadialDistributionTest, OpenSurfaceUsesInnerCentres) {
  const SurfaceMesh patch = MakeSurface(SquarePatchMesh(1, 4));
  absl::StatusOr<SurfacePacking> packing =
      SampleSurfaceMaximalPoissonDisks(patch, RadiusFor(patch, 4000), 6);
  ASSERT_TRUE(packing.ok()) << packing.status();
  absl::StatusOr<RadialDistribution> g = ComputeSurfaceRadialDistribution(patch, *packing);
  ASSERT_TRUE(g.ok()) << g.status();
  const double inset = 4 * g->hex_spacing;
  int64_t inner = 0;
  for (const Point3& p : packing->centres) {
    inner += p.x > inset && p.x < 1 - inset && p.y > inset && p.y < 1 - inset;
  }
  EXPECT_EQ(g->reference_count, inner);
  EXPECT_LT(g->reference_count, static_cast<int64_t>(packing->centres.size()));
  EXPECT_NEAR(MeanOver(*g, 2.5, 4), 1, 0.1);
  // Farther than any centre is from the boundary: no reference.
  RadialDistributionOptions far;
  far.max_distance = 0.6 / g->hex_spacing;
  EXPECT_EQ(ComputeSurfaceRadialDistribution(patch, *packing, far).status().code(),
            absl::StatusCode::kFailedPrecondition);
}

TEST(SurfaceRadialDistributionTest, RefusesBadOptionsAndStops) {
  const SurfaceMesh sphere = MakeSurface(IcosphereMesh(1, 2));
  const SurfacePacking points = RandomPoints(sphere, 100, 7);
  RadialDistributionOptions bad;
  bad.bins = 0;
  EXPECT_EQ(ComputeSurfaceRadialDistribution(sphere, points, bad).status().code(),
            absl::StatusCode::kInvalidArgument);
  bad = {};
  bad.max_distance = NAN;
  EXPECT_EQ(ComputeSurfaceRadialDistribution(sphere, points, bad).status().code(),
            absl::StatusCode::kInvalidArgument);
  bad = {};
  bad.max_distance = 1e6;  // past the diagonal
  EXPECT_EQ(ComputeSurfaceRadialDistribution(sphere, points, bad).status().code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(ComputeSurfaceRadialDistribution(sphere, RandomPoints(sphere, 1, 7)).status().code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(SurfaceMeanLocalPsi6(sphere, RandomPoints(sphere, 6, 7)).status().code(),
            absl::StatusCode::kFailedPrecondition);
  std::atomic<bool> cancelled{true};
  const RunControl stop(RunControl::Clock::time_point::max(), &cancelled);
  EXPECT_EQ(ComputeSurfaceRadialDistribution(sphere, points, {}, stop).status().code(),
            absl::StatusCode::kCancelled);
  EXPECT_EQ(SurfaceMeanLocalPsi6(sphere, points, stop).status().code(),
            absl::StatusCode::kCancelled);
}

// A jittered triangular lattice on a tilted plane: the same |psi6| as the planar definition of
// the same points (distances and |psi6| do not change under a rotation).
TEST(SurfacePsi6Test, TiltedLatticeMatchesThePlane) {
  for (const uint64_t seed : {1, 2, 3}) {
    SCOPED_TRACE(seed);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> jitter(-0.01, 0.01);
    const double a = 0.04;
    std::vector<Point2> flat;
    for (int j = 0; j < 20; ++j) {
      for (int i = 0; i < 20; ++i) {
        flat.push_back({0.1 + a * (i + 0.5 * (j % 2)) + a * jitter(rng),
                        0.1 + a * std::sqrt(0.75) * j + a * jitter(rng)});
      }
    }
    // The plane z = 0 rotated by 40 degrees about the x axis, then by 25 about z.
    const double c1 = std::cos(0.7), s1 = std::sin(0.7), c2 = std::cos(0.44), s2 = std::sin(0.44);
    const auto lift = [&](Point2 p) {
      const Point3 q{p.x, c1 * p.y, s1 * p.y};
      return Point3{c2 * q.x - s2 * q.y, s2 * q.x + c2 * q.y, q.z};
    };
    RawMesh raw;
    for (const Point2 p : {Point2{0, 0}, Point2{1.2, 0}, Point2{1.2, 1.2}, Point2{0, 1.2}}) {
      raw.vertices.push_back(lift(p));
    }
    raw.triangles = {{0, 1, 2}, {0, 2, 3}};
    const SurfaceMesh plane = MakeSurface(raw);
    SurfacePacking surface;
    surface.radius = 0.5 * a;
    const Domain square = *Domain::FromWkt("POLYGON((0 0, 1.2 0, 1.2 1.2, 0 1.2, 0 0))");
    Packing planar(square, *SizingFunction::Uniform(0.5 * a)->BindTo(square));
    for (const Point2 p : flat) {
      surface.centres.push_back(lift(p));
      surface.triangles.push_back(p.x > p.y ? 0 : 1);
      planar.Add(p);
    }
    absl::StatusOr<double> psi6 = SurfaceMeanLocalPsi6(plane, surface);
    ASSERT_TRUE(psi6.ok()) << psi6.status();
    absl::StatusOr<OrientationalOrder> reference = BondOrientationalOrder(planar);
    ASSERT_TRUE(reference.ok()) << reference.status();
    EXPECT_NEAR(*psi6, reference->mean_local_psi6, 1e-9);
    EXPECT_GT(*psi6, 0.8);
  }
}

// MPS on a sphere: more order than uniform random points, less than a lattice.
TEST(SurfacePsi6Test, MpsBetweenRandomAndLattice) {
  const SurfaceMesh sphere = MakeSurface(IcosphereMesh(1, 3));
  for (const uint64_t seed : {1, 2}) {
    SCOPED_TRACE(seed);
    absl::StatusOr<SurfacePacking> packing =
        SampleSurfaceMaximalPoissonDisks(sphere, RadiusFor(sphere, 3000), seed);
    ASSERT_TRUE(packing.ok()) << packing.status();
    absl::StatusOr<double> mps = SurfaceMeanLocalPsi6(sphere, *packing);
    absl::StatusOr<double> random = SurfaceMeanLocalPsi6(sphere, RandomPoints(sphere, 3000, seed));
    ASSERT_TRUE(mps.ok()) << mps.status();
    ASSERT_TRUE(random.ok()) << random.status();
    EXPECT_GT(*mps, *random + 0.05);
    EXPECT_LT(*mps, 0.8);
  }
}

}  // namespace
}  // namespace disktune

#include "server/engine/mesh/delaunay_mesh.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "gtest/gtest.h"
#include "server/engine/analysis/point_set_distance.h"
#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/mesh/mesh_quality.h"
#include "server/engine/packing/packing.h"
#include "server/engine/packing/packing_verifier.h"
#include "server/engine/sampling/boundary_sampling.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"
#include "server/engine/tuning/density_tuner.h"
#include "tests/engine/packing_test_util.h"

namespace disktune {
namespace {

Packing EmptyPacking(const Domain& domain, double r) {
  return Packing(domain, *SizingFunction::Uniform(r)->BindTo(domain));
}

double SignedArea(const TriangleMesh& m, int64_t t) {
  return Cross(m.corner(t, 1) - m.corner(t, 0), m.corner(t, 2) - m.corner(t, 0)) / 2;
}

// A half-edge as (from, to, offset of `to` relative to `from`).
using HalfEdge = std::tuple<int32_t, int32_t, int, int>;

HalfEdge HalfEdgeOf(const TriangleMesh& m, int64_t t, int k) {
  const int j = (k + 1) % 3;
  int dx = 0, dy = 0;
  if (!m.offsets.empty()) {
    dx = m.offsets[t][j].x - m.offsets[t][k].x;
    dy = m.offsets[t][j].y - m.offsets[t][k].y;
  }
  return {m.triangles[t][k], m.triangles[t][j], dx, dy};
}

// Checks that the periodic mesh is a closed 2-manifold: every half-edge occurs once and has its
// twin; returns the edge count.
int64_t CheckClosedPeriodic(const TriangleMesh& m) {
  std::set<HalfEdge> halves;
  for (int64_t t = 0; t < m.triangle_count(); ++t) {
    EXPECT_EQ(m.offsets[t][0], PeriodOffset{}) << "triangle " << t;
    EXPECT_GT(SignedArea(m, t), 0) << "triangle " << t << " is not counter-clockwise";
    for (int k = 0; k < 3; ++k) {
      EXPECT_TRUE(halves.insert(HalfEdgeOf(m, t, k)).second)
          << "duplicate half-edge, triangle " << t;
    }
  }
  for (const auto& [a, b, dx, dy] : halves) {
    EXPECT_TRUE(halves.count({b, a, -dx, -dy})) << "half-edge " << a << "->" << b << " has no twin";
  }
  return static_cast<int64_t>(halves.size() / 2);
}

// Every triangle's circumcircle holds no centre strictly inside (the Delaunay property).
void CheckEmptyCircles(const Packing& packing, const TriangleMesh& m) {
  int64_t bad = 0;
  for (int64_t t = 0; t < m.triangle_count(); ++t) {
    const Point2 a = m.corner(t, 0), b = m.corner(t, 1), c = m.corner(t, 2);
    const Vector2 u = b - a, v = c - a;
    const double d = 2 * Cross(u, v);
    const Vector2 o{(v.y * SquaredLength(u) - u.y * SquaredLength(v)) / d,
                    (u.x * SquaredLength(v) - v.x * SquaredLength(u)) / d};
    const double radius = Length(o);
    const Point2 center = packing.domain().Wrap(a + o);
    packing.ForEachWithin(center, radius * (1 - 1e-9), [&](int32_t j, Vector2) {
      if (j != m.triangles[t][0] && j != m.triangles[t][1] && j != m.triangles[t][2]) ++bad;
    });
  }
  EXPECT_EQ(bad, 0);
}

// Every triangle lies in D by its centroid, is counter-clockwise and occurs once; no half-edge
// occurs twice (each edge in at most two triangles, consistently oriented).
void CheckPolygonMesh(const Packing& packing, const TriangleMesh& m) {
  std::set<std::array<int32_t, 3>> seen;
  std::set<HalfEdge> halves;
  for (int64_t t = 0; t < m.triangle_count(); ++t) {
    const Point2 a = m.corner(t, 0), b = m.corner(t, 1), c = m.corner(t, 2);
    EXPECT_TRUE(packing.domain().Contains({(a.x + b.x + c.x) / 3, (a.y + b.y + c.y) / 3}));
    EXPECT_GT(SignedArea(m, t), 0);
    std::array<int32_t, 3> key = m.triangles[t];
    std::sort(key.begin(), key.end());
    EXPECT_TRUE(seen.insert(key).second) << "duplicate triangle " << t;
    for (int k = 0; k < 3; ++k) EXPECT_TRUE(halves.insert(HalfEdgeOf(m, t, k)).second);
  }
}

TEST(DelaunayMeshTest, TorusMpsIsAClosedPeriodicDelaunayMeshWithAnglesIn30To120) {
  constexpr double kR = 0.02;
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE(seed);
    const Packing packing = TorusMps(1.0, kR, seed);
    const int64_t n = packing.size();
    ASSERT_GT(n, 1000);
    absl::StatusOr<TriangleMesh> mesh = DelaunayMesh(packing);
    ASSERT_TRUE(mesh.ok()) << mesh.status();
    EXPECT_EQ(mesh->period, 1.0);
    EXPECT_EQ(mesh->vertices, packing.centers());
    ASSERT_EQ(mesh->triangle_count(), 2 * n);
    ASSERT_EQ(mesh->offsets.size(), mesh->triangles.size());
    const int64_t edges = CheckClosedPeriodic(*mesh);
    EXPECT_EQ(n - edges + mesh->triangle_count(), 0);  // Euler characteristic of the torus
    CheckEmptyCircles(packing, *mesh);

    absl::StatusOr<MeshQuality> q = ComputeMeshQuality(*mesh, {.edge_length_unit = kR});
    ASSERT_TRUE(q.ok()) << q.status();
    EXPECT_EQ(q->edge_count, edges);
    EXPECT_EQ(q->boundary_edge_count, 0);
    EXPECT_GE(q->min_angle_deg, 30 - 1e-6);  // sin(angle) >= r / (2 R), R <= r
    EXPECT_LE(q->max_angle_deg, 120 + 1e-6);
    EXPECT_GE(q->l_min, 0.49);
    EXPECT_GE(q->min_edge_length, kR * (1 - 1e-9));
    EXPECT_LE(q->max_edge_length, 2 * kR * (1 + 1e-9));
    EXPECT_EQ(q->voronoi_cell_count, n);
    EXPECT_LE(q->max_voronoi_aspect, 2 * (1 + 1e-6));
    EXPECT_GT(q->obtuse_count, 0);  // plain MPS meshes have obtuse triangles (Table 3)
  }
}

TEST(DelaunayMeshTest, TorusOfOtherSideAndSmallCount) {
  // Side 3 with r = 0.5: about 20 disks, so the first ghost band spans a large part of the torus.
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    SCOPED_TRACE(seed);
    const Packing packing = TorusMps(3.0, 0.5, seed);
    absl::StatusOr<TriangleMesh> mesh = DelaunayMesh(packing);
    ASSERT_TRUE(mesh.ok()) << mesh.status();
    ASSERT_EQ(mesh->triangle_count(), 2 * packing.size());
    const int64_t edges = CheckClosedPeriodic(*mesh);
    EXPECT_EQ(packing.size() - edges + mesh->triangle_count(), 0);
    CheckEmptyCircles(packing, *mesh);
  }
}

TEST(DelaunayMeshTest, NearTriangularLatticeOnTorusHasAnglesNear60AndNoObtuse) {
  // 26 columns by 30 rows: the row spacing 1/30 is within 0.1 % of sqrt(3)/2 / 26.
  constexpr int kCols = 26, kRows = 30;
  Packing packing = EmptyPacking(*Domain::PeriodicSquare(1.0), 0.03);
  for (int j = 0; j < kRows; ++j) {
    for (int i = 0; i < kCols; ++i)
      packing.Add({(i + 0.5 * (j % 2) + 0.25) / kCols, (j + 0.3) / kRows});
  }
  absl::StatusOr<TriangleMesh> mesh = DelaunayMesh(packing);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  ASSERT_EQ(mesh->triangle_count(), 2 * kCols * kRows);
  CheckClosedPeriodic(*mesh);
  absl::StatusOr<MeshQuality> q = ComputeMeshQuality(*mesh);
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_EQ(q->obtuse_count, 0);
  EXPECT_NEAR(q->min_angle_deg, 60, 0.1);
  EXPECT_NEAR(q->max_angle_deg, 60, 0.1);
  EXPECT_NEAR(q->mean_voronoi_aspect, 2 / std::sqrt(3.0), 1e-2);
}

TEST(DelaunayMeshTest, SquareLatticeOnTorusIsCocircularButStillClosed) {
  // Every square's four corners are cocircular: ghost copies could pick different diagonals, so
  // this exercises the periodic triangulation's consistent tie-breaking.
  constexpr int kN = 10;
  Packing packing = EmptyPacking(*Domain::PeriodicSquare(1.0), 0.1);
  for (int j = 0; j < kN; ++j) {
    for (int i = 0; i < kN; ++i) packing.Add({(i + 0.5) / kN, (j + 0.5) / kN});
  }
  absl::StatusOr<TriangleMesh> mesh = DelaunayMesh(packing);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  ASSERT_EQ(mesh->triangle_count(), 2 * kN * kN);
  const int64_t edges = CheckClosedPeriodic(*mesh);
  EXPECT_EQ(edges, 3 * kN * kN);
  absl::StatusOr<MeshQuality> q = ComputeMeshQuality(*mesh);
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_NEAR(q->min_angle_deg, 45, 1e-9);
  EXPECT_NEAR(q->max_angle_deg, 90, 1e-9);
  EXPECT_EQ(q->obtuse_count, 0);
}

TEST(DelaunayMeshTest, TriangularLatticePatchIsAllEquilateral) {
  // kRows rows of kCols points, odd rows shifted by half a spacing, in the polygon that runs
  // through the patch's outer points (its sides zig-zag, so the 120-degree triangles of the
  // convex hull fall outside D). Collinear boundary points have equal coordinates, so round-off
  // makes no slivers.
  constexpr int kCols = 12, kRows = 9;
  const double h = std::sqrt(3.0) / 2;
  const auto at = [&](int i, int j) { return Point2{i + 0.5 * (j % 2), j * h}; };
  Ring ring;
  for (int i = 0; i < kCols; ++i) ring.push_back(at(i, 0));
  for (int j = 1; j < kRows; ++j) ring.push_back(at(kCols - 1, j));
  for (int i = kCols - 2; i >= 0; --i) ring.push_back(at(i, kRows - 1));
  for (int j = kRows - 2; j >= 1; --j) ring.push_back(at(0, j));
  const absl::StatusOr<Domain> domain = Domain::Polygonal({Polygon{{ring}}});
  ASSERT_TRUE(domain.ok()) << domain.status();
  Packing packing = EmptyPacking(*domain, 1.0);
  for (int j = 0; j < kRows; ++j) {
    for (int i = 0; i < kCols; ++i) packing.Add(at(i, j));
  }
  absl::StatusOr<TriangleMesh> mesh = DelaunayMesh(packing);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->period, 0);
  EXPECT_TRUE(mesh->offsets.empty());
  ASSERT_EQ(mesh->triangle_count(), 2 * (kCols - 1) * (kRows - 1));
  CheckPolygonMesh(packing, *mesh);
  absl::StatusOr<MeshQuality> q = ComputeMeshQuality(*mesh);
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_NEAR(q->min_angle_deg, 60, 1e-9);
  EXPECT_NEAR(q->max_angle_deg, 60, 1e-9);
  EXPECT_EQ(q->obtuse_count, 0);
  EXPECT_NEAR(q->l_min, 1, 1e-12);
  EXPECT_EQ(q->angles.counts[59] + q->angles.counts[60], 3 * mesh->triangle_count());
  EXPECT_EQ(q->voronoi_cell_count, (kCols - 2) * (kRows - 2));  // the interior vertices
  EXPECT_NEAR(q->max_voronoi_aspect, 2 / std::sqrt(3.0), 1e-9);
  EXPECT_NEAR(q->mean_voronoi_aspect, 2 / std::sqrt(3.0), 1e-9);
  // A disc: V - E + F = 1.
  EXPECT_EQ(kCols * kRows - q->edge_count + q->triangle_count, 1);
}

TEST(DelaunayMeshTest, PolygonMpsTrianglesLieInsideAndOccurOnce) {
  for (const char* file :
       {"l_shape_holes.wkt", "comb.wkt", "annulus_notch.wkt", "multipolygon.wkt"}) {
    const Domain domain = FromWktFile(file);
    const Box2 box = domain.bounding_box();
    const double r = std::max(box.width(), box.height()) / 60;
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      SCOPED_TRACE(std::string(file) + " seed " + std::to_string(seed));
      absl::StatusOr<Packing> packing =
          SampleMaximalPoissonDisks(domain, *SizingFunction::Uniform(r)->BindTo(domain), seed);
      ASSERT_TRUE(packing.ok()) << packing.status();
      absl::StatusOr<TriangleMesh> mesh = DelaunayMesh(*packing);
      ASSERT_TRUE(mesh.ok()) << mesh.status();
      EXPECT_GT(mesh->triangle_count(), packing->size());
      CheckPolygonMesh(*packing, *mesh);
      CheckEmptyCircles(*packing, *mesh);
    }
  }
}

TEST(DelaunayMeshTest, ConvexPolygonKeepsTheWholeTriangulation) {
  // In a convex D every centroid lies in D, so the mesh is the full Delaunay triangulation of a
  // disc: V - E + F = 1 and F = 2V - 2 - h (h hull vertices = boundary edges).
  const Domain domain = *Domain::FromWkt("POLYGON((0 0, 1 0, 1 1, 0 1, 0 0))");
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    absl::StatusOr<Packing> packing =
        SampleMaximalPoissonDisks(domain, *SizingFunction::Uniform(0.03)->BindTo(domain), seed);
    ASSERT_TRUE(packing.ok()) << packing.status();
    absl::StatusOr<TriangleMesh> mesh = DelaunayMesh(*packing);
    ASSERT_TRUE(mesh.ok()) << mesh.status();
    CheckPolygonMesh(*packing, *mesh);
    absl::StatusOr<MeshQuality> q = ComputeMeshQuality(*mesh);
    ASSERT_TRUE(q.ok()) << q.status();
    const int64_t v = packing->size();
    EXPECT_EQ(v - q->edge_count + q->triangle_count, 1);
    EXPECT_EQ(q->triangle_count, 2 * v - 2 - q->boundary_edge_count);
  }
}

std::set<std::pair<int32_t, int32_t>> UndirectedEdges(const TriangleMesh& m) {
  std::set<std::pair<int32_t, int32_t>> edges;
  for (const auto& t : m.triangles) {
    for (int k = 0; k < 3; ++k) {
      edges.insert(std::minmax(t[k], t[(k + 1) % 3]));
    }
  }
  return edges;
}

int MissingSubsegments(const Packing& packing, const TriangleMesh& m) {
  const auto edges = UndirectedEdges(m);
  int missing = 0;
  for (const auto& [i, j] : BoundarySubsegmentDisks(packing))
    missing += edges.count(std::minmax(i, j)) == 0;
  return missing;
}

// Whether every polygon vertex is the centre of a pinned disk (then the mesh tiles D exactly).
bool EveryVertexPinned(const Packing& packing) {
  std::set<std::pair<double, double>> pinned;
  for (int32_t i = 0; i < packing.size(); ++i) {
    if (packing.pinned(i)) pinned.insert({packing.center(i).x, packing.center(i).y});
  }
  for (const Point2& v : packing.domain().vertices()) {
    if (pinned.count({v.x, v.y}) == 0) return false;
  }
  return true;
}

void ExpectConforming(const Packing& packing, const std::string& where) {
  const auto mesh = DelaunayMesh(packing);
  ASSERT_TRUE(mesh.ok()) << where << ": " << mesh.status();
  ASSERT_GT(BoundarySubsegmentDisks(packing).size(), 0u) << where;
  EXPECT_EQ(MissingSubsegments(packing, *mesh), 0) << where;
  double area = 0;
  for (int64_t t = 0; t < mesh->triangle_count(); ++t) {
    const double a = SignedArea(*mesh, t);
    ASSERT_GT(a, 0) << where;
    area += a;
  }
  ASSERT_TRUE(EveryVertexPinned(packing)) << where;
  const double expected = packing.domain().area();
  EXPECT_NEAR(area, expected, 1e-9 * expected) << where;
}

// A copy without the pinned flags: the plain Delaunay path on the same centres.
Packing Unpinned(const Packing& packing) {
  Packing out(packing.domain(), packing.sizing());
  for (const Point2& p : packing.centers()) out.Add(p);
  return out;
}

TEST(DelaunayMeshTest, ConformingPackingsHaveEveryBoundarySubsegmentAsAnEdge) {
  int plain_missing = 0;
  for (const char* shape :
       {"annulus_notch.wkt", "comb.wkt", "l_shape_holes.wkt", "multipolygon.wkt"}) {
    const Domain domain = FromWktFile(shape);
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      for (const bool radial : {false, true}) {
        // Radii below the annulus's 0.0196 edges, so every vertex is pinned.
        const SizingFunction sizing =
            radial ? *SizingFunction::Radial({0.5, 0.5}, 0.006, 0.05, 0.006, 0.019)->BindTo(domain)
                   : *SizingFunction::Uniform(0.012)->BindTo(domain);
        const auto packing = SampleBoundaryConformingPacking(domain, sizing, seed);
        ASSERT_TRUE(packing.ok()) << packing.status();
        const std::string where = std::string(shape) + (radial ? " radial" : " uniform") +
                                  " seed " + std::to_string(seed);
        ExpectConforming(*packing, where);
        const Packing plain = Unpinned(*packing);
        const auto plain_mesh = DelaunayMesh(plain);
        ASSERT_TRUE(plain_mesh.ok());
        plain_missing += MissingSubsegments(*packing, *plain_mesh);
      }
    }
  }
  // Why the conforming path is constrained: plain Delaunay of the same centres misses some
  // (51 when measured: 41 in the comb, whose 8-degree spikes bring edges close, 7 at the
  // annulus's notch, 3 in the L-shape and the multipolygon).
  std::printf("plain Delaunay misses %d boundary sub-segments over the 24 conforming packings\n",
              plain_missing);
  EXPECT_GT(plain_missing, 0);
}

TEST(DelaunayMeshTest, ConformingAfterTuning) {
  const Domain domain = FromWktFile("l_shape_holes.wkt");
  const SizingFunction sizing = *SizingFunction::Uniform(0.02)->BindTo(domain);
  for (const double target : {0.7, 0.45}) {
    auto packing = SampleBoundaryConformingPacking(domain, sizing, 4);
    ASSERT_TRUE(packing.ok());
    TuningOptions options;
    options.target_density = target;
    options.seed = 2;
    auto tuner = DensityTuner::Create(*packing, options);
    ASSERT_TRUE(tuner.ok());
    tuner->RunToStop(*packing, RunControl());
    EXPECT_NEAR(packing->density(), target, 0.001);
    ExpectConforming(*packing, "L-shape tuned to " + std::to_string(target));
  }
}

TEST(DelaunayMeshTest, DegenerateInputs) {
  const Domain torus = *Domain::PeriodicSquare(1.0);
  const Domain square = *Domain::FromWkt("POLYGON((0 0, 1 0, 1 1, 0 1, 0 0))");
  {
    absl::StatusOr<TriangleMesh> mesh = DelaunayMesh(EmptyPacking(torus, 0.1));
    ASSERT_TRUE(mesh.ok()) << mesh.status();
    EXPECT_EQ(mesh->triangle_count(), 0);
  }
  {
    Packing collinear = EmptyPacking(square, 0.1);
    for (int i = 0; i < 5; ++i) collinear.Add({0.1 + 0.2 * i, 0.5});
    absl::StatusOr<TriangleMesh> mesh = DelaunayMesh(collinear);
    ASSERT_TRUE(mesh.ok()) << mesh.status();
    EXPECT_EQ(mesh->triangle_count(), 0);
    EXPECT_EQ(mesh->vertices.size(), 5u);
  }
  for (const Domain* d : {&torus, &square}) {
    Packing twins = EmptyPacking(*d, 0.1);
    twins.Add({0.2, 0.2});
    twins.Add({0.7, 0.3});
    twins.Add({0.4, 0.8});
    twins.Add({0.7, 0.3});
    absl::StatusOr<TriangleMesh> mesh = DelaunayMesh(twins);
    EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument) << mesh.status();
    EXPECT_NE(mesh.status().message().find("disks 1 and 3"), std::string::npos) << mesh.status();
  }
  {
    // Three disks on a torus: too few for a valid ghost band, so the result comes from the
    // fallbacks: a closed periodic mesh of 6 triangles or a clear refusal.
    Packing few = EmptyPacking(torus, 0.2);
    few.Add({0.1, 0.2});
    few.Add({0.6, 0.35});
    few.Add({0.3, 0.75});
    absl::StatusOr<TriangleMesh> mesh = DelaunayMesh(few);
    if (mesh.ok()) {
      EXPECT_EQ(mesh->triangle_count(), 6);
      CheckClosedPeriodic(*mesh);
    } else {
      EXPECT_EQ(mesh.status().code(), absl::StatusCode::kFailedPrecondition) << mesh.status();
    }
  }
}

TEST(DelaunayMeshTest, HonoursCancellationAndDeadline) {
  const Packing packing = TorusMps(1.0, 0.02, 7);
  std::atomic<bool> cancelled{true};
  absl::StatusOr<TriangleMesh> mesh =
      DelaunayMesh(packing, RunControl(RunControl::Clock::time_point::max(), &cancelled));
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kCancelled);
  mesh = DelaunayMesh(packing, RunControl(RunControl::Clock::now(), nullptr));
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kDeadlineExceeded);
}

}  // namespace
}  // namespace disktune

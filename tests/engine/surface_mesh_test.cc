#include "server/engine/domain/surface_mesh.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/engine/surface_test_util.h"

namespace disktune {
namespace {

using ::testing::HasSubstr;

absl::Status CreateStatus(RawMesh raw) {
  return SurfaceMesh::Create(std::move(raw.vertices), std::move(raw.triangles)).status();
}

void ExpectRefused(RawMesh raw, const std::string& substring) {
  const absl::Status s = CreateStatus(std::move(raw));
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
  EXPECT_THAT(std::string(s.message()), HasSubstr(substring));
}

TEST(SurfaceMeshTest, ClosedAndOpenSurfacesHaveTheirAreaAndEulerCharacteristic) {
  const SurfaceMesh cube = MakeSurface(CubeMesh(2));
  EXPECT_NEAR(cube.area(), 24, 1e-12);
  EXPECT_EQ(cube.euler_characteristic(), 2);
  EXPECT_EQ(cube.boundary_edge_count(), 0);
  EXPECT_EQ(cube.bounding_box().hi, (Point3{2, 2, 2}));

  const SurfaceMesh patch = MakeSurface(SquarePatchMesh(3, 4));
  EXPECT_NEAR(patch.area(), 9, 1e-12);
  EXPECT_EQ(patch.euler_characteristic(), 1);
  EXPECT_EQ(patch.boundary_edge_count(), 16);

  const SurfaceMesh sphere = MakeSurface(IcosphereMesh(1, 2));
  EXPECT_EQ(sphere.euler_characteristic(), 2);
  // Inscribed in the unit sphere: a little less than its area.
  EXPECT_LT(sphere.area(), 4 * std::numbers::pi);
  EXPECT_GT(sphere.area(), 0.97 * 4 * std::numbers::pi);

  const SurfaceMesh torus = MakeSurface(TorusMesh());
  EXPECT_EQ(torus.euler_characteristic(), 0);
  EXPECT_EQ(torus.triangle_count(), 256);
}

TEST(SurfaceMeshTest, UnusedVerticesAreIgnored) {
  RawMesh raw = SquarePatchMesh(1, 1);
  raw.vertices.push_back({50, 50, 50});
  const SurfaceMesh mesh = MakeSurface(std::move(raw));
  EXPECT_EQ(mesh.euler_characteristic(), 1);
  EXPECT_EQ(mesh.bounding_box().hi, (Point3{1, 1, 0}));
}

TEST(SurfaceMeshTest, RefusesNonFiniteCoordinatesWithTheVertex) {
  for (const double bad : {std::numeric_limits<double>::quiet_NaN(),
                           std::numeric_limits<double>::infinity(), -1e101}) {
    RawMesh raw = CubeMesh();
    raw.vertices[5].y = bad;
    ExpectRefused(std::move(raw), "vertex 5 has the coordinate");
  }
}

TEST(SurfaceMeshTest, RefusesIndicesOutOfRangeWithTheTriangle) {
  RawMesh raw = CubeMesh();
  raw.triangles[3][1] = 8;
  ExpectRefused(raw, "triangle 3 (");
  ExpectRefused(raw, "index 8 is outside [0, 8)");
  raw.triangles[3][1] = -1;
  ExpectRefused(std::move(raw), "index -1 is outside");
}

TEST(SurfaceMeshTest, RefusesDegenerateTriangles) {
  RawMesh repeated = SquarePatchMesh();
  repeated.triangles[2] = {4, 4, 5};
  ExpectRefused(std::move(repeated), "triangle 2 (4, 4, 5) is degenerate: it repeats a vertex");

  RawMesh collinear;
  collinear.vertices = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {0, 1, 0}};
  collinear.triangles = {{0, 1, 3}, {0, 1, 2}};
  ExpectRefused(std::move(collinear), "triangle 1 (0, 1, 2) is degenerate: its area");

  RawMesh coincident;
  coincident.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 0, 0}};
  coincident.triangles = {{0, 1, 2}};
  ExpectRefused(std::move(coincident), "is degenerate");
}

TEST(SurfaceMeshTest, RefusesRepeatedTrianglesInAnyOrder) {
  RawMesh raw = CubeMesh();
  raw.triangles.push_back({raw.triangles[4][2], raw.triangles[4][0], raw.triangles[4][1]});
  ExpectRefused(std::move(raw), "triangle 12 (");
}

TEST(SurfaceMeshTest, RefusesNonManifoldEdges) {
  // Three fins on the edge (0, 1).
  RawMesh raw;
  raw.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
  raw.triangles = {{0, 1, 2}, {0, 1, 3}, {1, 0, 4}};
  ExpectRefused(std::move(raw),
                "the edge (0, 1) is non-manifold: it lies in 3 triangles (0, 1, 2)");
}

TEST(SurfaceMeshTest, RefusesEmptyAndOversizedMeshesBeforeAnyWork) {
  ExpectRefused(RawMesh{}, "no triangle");
  RawMesh big;
  big.vertices.resize(static_cast<size_t>(kMaxSurfaceVertices) + 1);  // all zero: never read
  ExpectRefused(std::move(big), "at most 2000000");
  RawMesh many;
  many.triangles.resize(static_cast<size_t>(kMaxSurfaceTriangles) + 1, MeshTriangle{0, 0, 0});
  ExpectRefused(std::move(many), "at most 4000000");
}

TEST(SurfaceMeshTest, ClosestPointOnTriangle) {
  const Triangle3 t{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_EQ(ClosestPointOnTriangle({0.25, 0.25, 3}, t), (Point3{0.25, 0.25, 0}));
  EXPECT_EQ(ClosestPointOnTriangle({-1, -1, 0}, t), (Point3{0, 0, 0}));
  EXPECT_EQ(ClosestPointOnTriangle({0.5, -2, 1}, t), (Point3{0.5, 0, 0}));
  const Point3 hyp = ClosestPointOnTriangle({1, 1, 0}, t);
  EXPECT_NEAR(hyp.x, 0.5, 1e-15);
  EXPECT_NEAR(hyp.y, 0.5, 1e-15);
}

}  // namespace
}  // namespace disktune

#include "server/engine/mesh/mesh_quality.h"

#include <cmath>
#include <numeric>
#include <vector>

#include "gtest/gtest.h"
#include "server/engine/mesh/delaunay_mesh.h"

namespace disktune {
namespace {

int64_t Total(const Histogram& h) {
  return std::accumulate(h.counts.begin(), h.counts.end(), int64_t{0});
}

TEST(MeshQualityTest, RightIsoscelesTriangle) {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0}, {2, 0}, {0, 2}};
  mesh.triangles = {{0, 1, 2}};
  absl::StatusOr<MeshQuality> q = ComputeMeshQuality(mesh);
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_EQ(q->vertex_count, 3);
  EXPECT_EQ(q->triangle_count, 1);
  EXPECT_EQ(q->edge_count, 3);
  EXPECT_EQ(q->boundary_edge_count, 3);
  EXPECT_NEAR(q->min_angle_deg, 45, 1e-12);
  EXPECT_NEAR(q->max_angle_deg, 90, 1e-12);
  EXPECT_NEAR(q->mean_min_angle_deg, 45, 1e-12);
  EXPECT_EQ(q->obtuse_count, 0);  // exactly 90 degrees is not obtuse
  EXPECT_DOUBLE_EQ(q->min_edge_length, 2);
  EXPECT_DOUBLE_EQ(q->max_edge_length, 2 * std::sqrt(2.0));
  EXPECT_NEAR(q->l_min, 1 / std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(q->mean_edge_length, (4 + 2 * std::sqrt(2.0)) / 3, 1e-15);
  ASSERT_EQ(q->angles.counts.size(), 180u);
  EXPECT_EQ(q->angles.counts[44] + q->angles.counts[45], 2);
  EXPECT_EQ(q->angles.counts[89] + q->angles.counts[90], 1);
  EXPECT_EQ(Total(q->angles), 3);
  EXPECT_EQ(Total(q->edge_lengths), 3);
  EXPECT_EQ(q->voronoi_cell_count, 0);  // no vertex has a closed fan
  EXPECT_EQ(q->voronoi_aspect, std::vector<double>(3, 0.0));
}

TEST(MeshQualityTest, ObtuseTriangleAndEdgeUnit) {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0}, {4, 0}, {2, 1}};
  mesh.triangles = {{0, 1, 2}};
  absl::StatusOr<MeshQuality> q = ComputeMeshQuality(
      mesh, {.edge_length_unit = 1, .edge_length_range = 5, .edge_length_bins = 5});
  ASSERT_TRUE(q.ok()) << q.status();
  const double apex = 2 * std::atan(2.0) * 180 / std::acos(-1.0);  // 126.87 degrees
  EXPECT_NEAR(q->max_angle_deg, apex, 1e-12);
  EXPECT_NEAR(q->min_angle_deg, (180 - apex) / 2, 1e-12);
  EXPECT_EQ(q->obtuse_count, 1);
  EXPECT_NEAR(q->l_min, std::sqrt(5.0) / 4, 1e-15);
  // Lengths sqrt(5), sqrt(5), 4 in unit 1 over [0, 5) in 5 bins.
  EXPECT_EQ(q->edge_lengths.counts, (std::vector<int64_t>{0, 0, 2, 0, 1}));
  EXPECT_EQ(q->edge_length_unit, 1);
}

TEST(MeshQualityTest, TwoTrianglesShareAnEdge) {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  absl::StatusOr<MeshQuality> q = ComputeMeshQuality(mesh);
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_EQ(q->edge_count, 5);
  EXPECT_EQ(q->boundary_edge_count, 4);
  EXPECT_EQ(q->vertex_count - q->edge_count + q->triangle_count, 1);
  EXPECT_NEAR(q->mean_edge_length, (4 + std::sqrt(2.0)) / 5, 1e-15);
  // Default unit: the mean edge length.
  EXPECT_DOUBLE_EQ(q->edge_length_unit, q->mean_edge_length);
}

TEST(MeshQualityTest, HexagonFanHasTheLatticeVoronoiAspect) {
  // A centre vertex with six equilateral triangles of side 1.
  TriangleMesh mesh;
  mesh.vertices.push_back({0, 0});
  for (int k = 0; k < 6; ++k) {
    const double a = k * std::acos(-1.0) / 3;
    mesh.vertices.push_back({std::cos(a), std::sin(a)});
  }
  for (int k = 0; k < 6; ++k) mesh.triangles.push_back({0, 1 + k, 1 + (k + 1) % 6});
  absl::StatusOr<MeshQuality> q = ComputeMeshQuality(mesh);
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_EQ(q->edge_count, 12);
  EXPECT_EQ(q->boundary_edge_count, 6);
  EXPECT_NEAR(q->min_angle_deg, 60, 1e-12);
  EXPECT_NEAR(q->max_angle_deg, 60, 1e-12);
  EXPECT_EQ(q->voronoi_cell_count, 1);
  // Cell circumradius 1/sqrt(3) over inradius 1/2.
  EXPECT_NEAR(q->voronoi_aspect[0], 2 / std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(q->mean_voronoi_aspect, 2 / std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(q->max_voronoi_aspect, 2 / std::sqrt(3.0), 1e-12);
  for (int v = 1; v <= 6; ++v) EXPECT_EQ(q->voronoi_aspect[v], 0);
  EXPECT_EQ(Total(q->voronoi_aspects), 1);
}

TEST(MeshQualityTest, OneVertexTorus) {
  // The unit torus with one vertex: two right triangles, three edges, V - E + F = 0.
  TriangleMesh mesh;
  mesh.period = 1;
  mesh.vertices = {{0.25, 0.5}};
  mesh.triangles = {{0, 0, 0}, {0, 0, 0}};
  mesh.offsets = {{PeriodOffset{0, 0}, PeriodOffset{1, 0}, PeriodOffset{1, 1}},
                  {PeriodOffset{0, 0}, PeriodOffset{1, 1}, PeriodOffset{0, 1}}};
  absl::StatusOr<MeshQuality> q = ComputeMeshQuality(mesh);
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_EQ(q->edge_count, 3);
  EXPECT_EQ(q->boundary_edge_count, 0);
  EXPECT_EQ(q->vertex_count - q->edge_count + q->triangle_count, 0);
  EXPECT_NEAR(q->min_angle_deg, 45, 1e-12);
  EXPECT_NEAR(q->max_angle_deg, 90, 1e-12);
  EXPECT_NEAR(q->l_min, 1 / std::sqrt(2.0), 1e-15);
  EXPECT_EQ(q->voronoi_cell_count, 1);
  EXPECT_NEAR(q->voronoi_aspect[0], std::sqrt(2.0), 1e-12);  // (sqrt(2)/2) / (1/2)
}

TEST(MeshQualityTest, EmptyMesh) {
  absl::StatusOr<MeshQuality> q = ComputeMeshQuality(TriangleMesh{});
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_EQ(q->triangle_count, 0);
  EXPECT_EQ(q->edge_count, 0);
  EXPECT_EQ(q->min_angle_deg, 0);
  EXPECT_EQ(q->l_min, 0);
}

TEST(MeshQualityTest, RejectsBadMeshesAndOptions) {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0}, {1, 0}, {0, 1}};
  mesh.triangles = {{0, 1, 3}};
  EXPECT_EQ(ComputeMeshQuality(mesh).status().code(), absl::StatusCode::kInvalidArgument);
  mesh.triangles = {{0, 1, 2}};
  mesh.offsets = {{}, {}};
  EXPECT_EQ(ComputeMeshQuality(mesh).status().code(), absl::StatusCode::kInvalidArgument);
  mesh.offsets = {{}};
  EXPECT_EQ(ComputeMeshQuality(mesh).status().code(), absl::StatusCode::kInvalidArgument)
      << "offsets without a period";
  mesh.offsets.clear();
  EXPECT_EQ(ComputeMeshQuality(mesh, {.angle_bins = 0}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ComputeMeshQuality(mesh, {.aspect_range = 1}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ComputeMeshQuality(mesh, {.edge_length_unit = NAN}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace disktune

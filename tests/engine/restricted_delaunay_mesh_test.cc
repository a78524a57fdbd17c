// The restricted Delaunay triangulation of surface packings: a consistently oriented 2-manifold
// with the input's Euler characteristic, every edge shorter than 2 r (neighbouring cells meet
// within r of both centres), and a coarse sampling reported instead of a broken mesh.
#include "server/engine/mesh/restricted_delaunay_mesh.h"

#include <algorithm>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "server/engine/sampling/surface_mps.h"
#include "tests/engine/surface_test_util.h"

namespace disktune {
namespace {

struct MeshCase {
  std::string name;
  RawMesh mesh;
  double radius;
};

TEST(RestrictedDelaunayMeshTest, FineSamplingsGiveManifoldsOfTheInputsTopology) {
  for (const MeshCase& c :
       {MeshCase{"sphere", IcosphereMesh(1, 3), 0.1},
        MeshCase{"torus", TorusMesh(1, 0.4, 48, 24), 0.05}, MeshCase{"cube", CubeMesh(1), 0.08},
        MeshCase{"patch", SquarePatchMesh(1, 3), 0.06}}) {
    SCOPED_TRACE(c.name);
    const SurfaceMesh mesh = MakeSurface(c.mesh);
    for (const uint64_t seed : {1, 2}) {
      const SurfacePacking packing = *SampleSurfaceMaximalPoissonDisks(mesh, c.radius, seed);
      absl::StatusOr<SurfaceTriangleMesh> rdt = RestrictedDelaunayMesh(mesh, packing);
      ASSERT_TRUE(rdt.ok()) << rdt.status();
      EXPECT_EQ(rdt->euler_characteristic, mesh.euler_characteristic());
      EXPECT_EQ(rdt->vertices, packing.centres);
      if (mesh.boundary_edge_count() == 0) {
        EXPECT_EQ(rdt->boundary_edge_count, 0);
      }
      // Consistent orientation: no directed edge twice.
      std::set<std::pair<int32_t, int32_t>> directed;
      for (const MeshTriangle& f : rdt->triangles) {
        for (int e = 0; e < 3; ++e) {
          EXPECT_TRUE(directed.insert({f[e], f[(e + 1) % 3]}).second);
          EXPECT_LE(Distance(rdt->vertices[static_cast<size_t>(f[e])],
                             rdt->vertices[static_cast<size_t>(f[(e + 1) % 3])]),
                    2 * c.radius * (1 + 1e-9));
        }
      }
      // On a closed surface every centre is a vertex.
      if (mesh.boundary_edge_count() == 0) {
        std::set<int32_t> used;
        for (const MeshTriangle& f : rdt->triangles) used.insert(f.begin(), f.end());
        EXPECT_EQ(used.size(), packing.centres.size());
      }
    }
  }
}

TEST(RestrictedDelaunayMeshTest, ReportsASamplingTooCoarseForTheSurface) {
  // A few disks on the unit cube or on a torus of tube radius 0.4: no triangulation of their
  // topology. The radius is the only input; the message says what is wrong.
  for (const MeshCase& c :
       {MeshCase{"cube", CubeMesh(1), 1.5}, MeshCase{"torus", TorusMesh(1, 0.4, 24, 12), 1.5}}) {
    SCOPED_TRACE(c.name);
    const SurfaceMesh mesh = MakeSurface(c.mesh);
    const SurfacePacking packing = *SampleSurfaceMaximalPoissonDisks(mesh, c.radius, 3);
    const absl::Status s = RestrictedDelaunayMesh(mesh, packing).status();
    EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition) << s;
    EXPECT_THAT(std::string(s.message()), ::testing::HasSubstr("the sampling is too coarse"));
    EXPECT_THAT(
        std::string(s.message()),
        ::testing::HasSubstr(absl::StrCat("where the input's is ", mesh.euler_characteristic())));
  }
}

}  // namespace
}  // namespace disktune

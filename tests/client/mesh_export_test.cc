// The client's mesh writers: torus unwrapping by shifted vertex copies and the three formats,
// with exact expected text.
#include "client/mesh_export.h"

#include <sstream>
#include <string>
#include <vector>

#include "client/mesh_reader.h"
#include "gtest/gtest.h"

namespace disktune {
namespace {

TEST(UnwrapMeshTest, CopiesEachShiftedCornerOnce) {
  // Vertices 0 (0.9, 0.5), 1 (0.1, 0.5), 2 (0.5, 0.5); two triangles use vertex 1 across x = 1.
  const std::vector<double> xy = {0.9, 0.5, 0.1, 0.5, 0.5, 0.5};
  const std::vector<int32_t> triangles = {0, 1, 2, 2, 1, 0};
  const std::vector<int32_t> offsets = {0, 0, 1, 0, 0, 0, 0, 0, 1, 0, 0, -1};
  PlanarMesh mesh;
  ASSERT_TRUE(UnwrapMesh(xy, triangles, offsets, 1.0, &mesh));
  ASSERT_EQ(mesh.vertex_count(), 5);
  EXPECT_EQ(mesh.triangles, (std::vector<int32_t>{0, 3, 2, 2, 3, 4}));
  EXPECT_DOUBLE_EQ(mesh.xy[6], 1.1);  // vertex 1 + (1, 0)
  EXPECT_DOUBLE_EQ(mesh.xy[7], 0.5);
  EXPECT_DOUBLE_EQ(mesh.xy[8], 0.9);  // vertex 0 + (0, -1)
  EXPECT_DOUBLE_EQ(mesh.xy[9], -0.5);
}

TEST(UnwrapMeshTest, PlanarMeshesPassThroughAndBadInputIsRefused) {
  const std::vector<double> xy = {0, 0, 1, 0, 0, 1};
  PlanarMesh mesh;
  ASSERT_TRUE(UnwrapMesh(xy, {0, 1, 2}, {}, 0, &mesh));
  EXPECT_EQ(mesh.xy, xy);
  EXPECT_EQ(mesh.triangles, (std::vector<int32_t>{0, 1, 2}));
  EXPECT_FALSE(UnwrapMesh(xy, {0, 1, 3}, {}, 0, &mesh));                  // index out of range
  EXPECT_FALSE(UnwrapMesh(xy, {0, 1}, {}, 0, &mesh));                     // not 3 a triangle
  EXPECT_FALSE(UnwrapMesh(xy, {0, 1, 2}, {0, 0, 0, 0}, 1, &mesh));        // offsets too short
  EXPECT_FALSE(UnwrapMesh(xy, {0, 1, 2}, {0, 0, 0, 0, 0, 0}, 0, &mesh));  // offsets, planar
}

TEST(WriteMeshTest, ObjOffAndVtkText) {
  PlanarMesh mesh;
  mesh.xy = {0, 0, 1, 0, 0, 0.5};
  mesh.triangles = {0, 1, 2};
  std::ostringstream obj, off, vtk;
  WriteMesh(mesh, MeshFormat::kObj, obj);
  WriteMesh(mesh, MeshFormat::kOff, off);
  WriteMesh(mesh, MeshFormat::kVtk, vtk);
  EXPECT_EQ(obj.str(),
            "# disktune mesh: 3 vertices, 1 triangles\nv 0 0 0\nv 1 0 0\nv 0 0.5 0\nf 1 2 3\n");
  EXPECT_EQ(off.str(), "OFF\n3 1 0\n0 0 0\n1 0 0\n0 0.5 0\n3 0 1 2\n");
  EXPECT_EQ(vtk.str(),
            "# vtk DataFile Version 3.0\ndisktune mesh\nASCII\nDATASET POLYDATA\nPOINTS 3 "
            "double\n0 0 0\n1 0 0\n0 0.5 0\nPOLYGONS 1 4\n3 0 1 2\n");
}

TEST(WriteMeshTest, SurfaceMeshesCarryTheirZ) {
  PlanarMesh mesh;
  mesh.xy = {0, 0, 1, 0, 0, 0.5};
  mesh.z = {2, 0.25, -1};
  mesh.triangles = {0, 1, 2};
  std::ostringstream obj, off;
  WriteMesh(mesh, MeshFormat::kObj, obj);
  WriteMesh(mesh, MeshFormat::kOff, off);
  EXPECT_EQ(obj.str(),
            "# disktune mesh: 3 vertices, 1 triangles\nv 0 0 2\nv 1 0 0.25\nv 0 0.5 -1\nf 1 2 3\n");
  EXPECT_EQ(off.str(), "OFF\n3 1 0\n0 0 2\n1 0 0.25\n0 0.5 -1\n3 0 1 2\n");
}

// PLY as the client's own reader (the one `create --domain-mesh` uses) reads it back: the same
// vertices and triangles, z included.
TEST(WriteMeshTest, PlyReadsBackAsWritten) {
  PlanarMesh mesh;
  mesh.xy = {0, 0, 1, 0, 0, 0.5, 1, 1};
  mesh.z = {2, 0.25, -1, 0.1};
  mesh.triangles = {0, 1, 2, 1, 3, 2};
  std::ostringstream ply;
  WriteMesh(mesh, MeshFormat::kPly, ply);
  EXPECT_EQ(ply.str().substr(0, 21), "ply\nformat ascii 1.0\n");
  const auto read = cli::ReadMesh(ply.str(), "ply", "m.ply");
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_EQ(read->indices, mesh.triangles);
  EXPECT_EQ(read->coordinates, (std::vector<double>{0, 0, 2, 1, 0, 0.25, 0, 0.5, -1, 1, 1, 0.1}));
}

TEST(MeshFormatTest, ByExtension) {
  MeshFormat format;
  ASSERT_TRUE(MeshFormatForPath("a/b.OBJ", &format));
  EXPECT_EQ(format, MeshFormat::kObj);
  ASSERT_TRUE(MeshFormatForPath("m.off", &format));
  EXPECT_EQ(format, MeshFormat::kOff);
  ASSERT_TRUE(MeshFormatForPath("m.Ply", &format));
  EXPECT_EQ(format, MeshFormat::kPly);
  ASSERT_TRUE(MeshFormatForPath("m.vtk", &format));
  EXPECT_EQ(format, MeshFormat::kVtk);
  EXPECT_FALSE(MeshFormatForPath("m.stl", &format));
  EXPECT_FALSE(MeshFormatForPath("mesh", &format));
}

}  // namespace
}  // namespace disktune

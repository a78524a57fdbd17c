// The surface readers: OFF, OBJ and PLY (ASCII and binary) give the same mesh, polygons become
// fans, and what cannot be read is refused with the file and the line.
#include "client/mesh_reader.h"

#include <cstring>
#include <string>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace disktune::cli {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

// A unit square as one quad and a tetrahedron apex: 5 vertices, a quad and two triangles.
const std::vector<double> kCoordinates = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0.5, 0.5, 1};
const std::vector<int32_t> kIndices = {0, 1, 2, 0, 2, 3, 0, 1, 4, 1, 2, 4};

void ExpectMesh(const absl::StatusOr<MeshData>& mesh) {
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->coordinates, kCoordinates);
  EXPECT_EQ(mesh->indices, kIndices);
}

void ExpectError(const absl::StatusOr<MeshData>& mesh, const std::string& substring) {
  ASSERT_FALSE(mesh.ok());
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(mesh.status().message()), HasSubstr(substring));
}

TEST(MeshReaderTest, ReadsOff) {
  ExpectMesh(
      ReadMesh("OFF\n# a comment\n5 3 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 0.5 1\n"
               "4 0 1 2 3\n3 0 1 4  255 0 0\n3 1 2 4\n",
               "off", "m.off"));
  ExpectMesh(
      ReadMesh("OFF 5 3 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 0.5 1\n4 0 1 2 3\n3 0 1 4\n"
               "3 1 2 4\n",
               "off", "m.off"));
}

TEST(MeshReaderTest, ReadsObjWithEveryReferenceForm) {
  ExpectMesh(
      ReadMesh("# obj\no square\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\n"
               "v 0.5 0.5 1\nf 1/1/1 2/2/1 3//1 4\nf -5 -4 -1\nusemtl x\nf 2 3 5\n",
               "obj", "m.obj"));
}

TEST(MeshReaderTest, ReadsAsciiPly) {
  ExpectMesh(
      ReadMesh("ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 5\n"
               "property float x\nproperty float y\nproperty float z\n"
               "property uchar red\nelement face 3\n"
               "property list uchar int vertex_indices\nend_header\n"
               "0 0 0 1\n1 0 0 1\n1 1 0 1\n0 1 0 1\n0.5 0.5 1 1\n4 0 1 2 3\n3 0 1 4\n"
               "3 1 2 4\n",
               "ply", "m.ply"));
}

TEST(MeshReaderTest, ReadsBinaryLittleEndianPly) {
  std::string bytes =
      "ply\nformat binary_little_endian 1.0\nelement vertex 5\nproperty double x\n"
      "property double y\nproperty double z\nelement face 3\n"
      "property list uchar uint vertex_indices\nend_header\n";
  for (const double c : kCoordinates) bytes.append(reinterpret_cast<const char*>(&c), 8);
  const std::vector<std::vector<uint32_t>> faces = {{0, 1, 2, 3}, {0, 1, 4}, {1, 2, 4}};
  for (const auto& face : faces) {
    bytes.push_back(static_cast<char>(face.size()));
    for (const uint32_t v : face) bytes.append(reinterpret_cast<const char*>(&v), 4);
  }
  ExpectMesh(ReadMesh(bytes, "ply", "m.ply"));
  ExpectError(ReadMesh(bytes.substr(0, bytes.size() - 2), "ply", "m.ply"),
              "the binary data ends early");
}

TEST(MeshReaderTest, ErrorsSayTheFileAndTheLine) {
  ExpectError(ReadMesh("OFF\n2 1 0\n0 0 0\n1 zero 0\n3 0 1 2\n", "off", "bad.off"),
              "bad.off:4: \"zero\" is not a number");
  ExpectError(ReadMesh("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "off", "bad.off"),
              "bad.off:6: a face needs at least 3 vertices, got 2");
  ExpectError(ReadMesh("OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "off", "bad.off"),
              "bad.off:6: the header announces 3 vertices and 2 faces");
  ExpectError(ReadMesh("COFF\n", "off", "bad.off"), "bad.off:1: an OFF file starts with");
  ExpectError(ReadMesh("OFF\n3000000 1 0\n", "off", "big.off"),
              "big.off:2: 3000000 vertices; the server accepts at most 2000000");
  ExpectError(ReadMesh("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", "obj", "bad.obj"),
              "bad.obj:4: \"x\" is not a vertex reference");
  ExpectError(ReadMesh("v 0 0\n", "obj", "bad.obj"), "bad.obj:1: a vertex needs three");
  ExpectError(ReadMesh("v 0 0 0\n", "obj", "bad.obj"), "no face");
  ExpectError(ReadMesh("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                       "property float y\nproperty float z\nend_header\n0 0 q\n",
                       "ply", "bad.ply"),
              "bad.ply:8: \"q\" is not a number");
  ExpectError(ReadMesh("ply\nformat binary_big_endian 1.0\nend_header\n", "ply", "bad.ply"),
              "bad.ply:2: format binary_big_endian is not read");
  const absl::StatusOr<MeshData> missing = ReadMeshFile("/nonexistent/m.off");
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  ExpectError(ReadMeshFile("m.stl"), "m.stl: the mesh format is taken from the extension");
}

TEST(MeshReaderTest, OutOfRangeIndicesAreLeftToTheServer) {
  // The reader keeps them; the server names the triangle.
  const absl::StatusOr<MeshData> mesh =
      ReadMesh("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "off", "m.off");
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_THAT(mesh->indices, ElementsAre(0, 1, 7));
}

// --vertex-radii FILE: one radius per vertex, any layout, comments; a bad number or a wrong
// count named with the file (and the line).
TEST(VertexRadiiReaderTest, ReadsOneRadiusPerVertex) {
  absl::StatusOr<std::vector<double>> radii =
      ReadVertexRadii("# r per vertex\n0.1 0.2\n\t0.3\r\n0.25e0 # the apex\n4e-1\n", "r.txt", 5);
  ASSERT_TRUE(radii.ok()) << radii.status();
  EXPECT_THAT(*radii, ElementsAre(0.1, 0.2, 0.3, 0.25, 0.4));
  // nan passes: the server refuses it with the vertex, as the mesh's coordinates.
  EXPECT_TRUE(ReadVertexRadii("nan 1 1", "r.txt", 3).ok());
}

TEST(VertexRadiiReaderTest, RefusesBadNumbersAndWrongCountsWithTheFileAndLine) {
  const auto error = [](const std::string& text, size_t count) {
    absl::StatusOr<std::vector<double>> radii = ReadVertexRadii(text, "r.txt", count);
    EXPECT_FALSE(radii.ok());
    EXPECT_EQ(radii.status().code(), absl::StatusCode::kInvalidArgument);
    return std::string(radii.status().message());
  };
  EXPECT_EQ(error("0.1\n0.2\n0.3x\n", 3), "r.txt:3: \"0.3x\" is not a number");
  EXPECT_EQ(error("0.1 0.2\n", 3),
            "r.txt: holds 2 radii; the mesh has 3 vertices (one radius per vertex)");
  EXPECT_EQ(error("0.1 0.2\n0.3\n0.4 0.5\n", 3),
            "r.txt:3: more radii than the mesh's 3 vertices (one radius per vertex)");
  EXPECT_EQ(error("", 1), "r.txt: holds 0 radii; the mesh has 1 vertices (one radius per vertex)");
  EXPECT_EQ(ReadVertexRadiiFile("/nonexistent/r.txt", 3).status().code(),
            absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace disktune::cli

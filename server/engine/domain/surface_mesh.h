// A surface domain S: a validated triangle mesh in 3D (guide section 10). A type of its own beside
// Domain rather than a third Domain kind: Domain's whole interface (Point2, Box2, Classify, clip
// vertices, minimum images, the WKT text) is planar and serves every planar phase, so a surface
// kind would have to answer each of those calls with "not applicable"; a separate type keeps the
// torus and polygon code untouched and lets the compiler say which code handles surfaces.
#ifndef DISKTUNE_SERVER_ENGINE_DOMAIN_SURFACE_MESH_H_
#define DISKTUNE_SERVER_ENGINE_DOMAIN_SURFACE_MESH_H_

#include <array>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "server/engine/geometry/geometry3.h"

namespace disktune {

// Caps on a surface mesh's size, checked before any other work (a mesh at the cap takes about
// 100 MB of vertices, triangles and per-triangle data).
inline constexpr int64_t kMaxSurfaceVertices = 2'000'000;
inline constexpr int64_t kMaxSurfaceTriangles = 4'000'000;

using MeshTriangle = std::array<int32_t, 3>;

class SurfaceMesh {
 public:
  // Validates and takes the mesh. INVALID_ARGUMENT, saying which vertex or triangle, for: more
  // than kMaxSurfaceVertices vertices or kMaxSurfaceTriangles triangles (checked first); no
  // triangle; a coordinate that is NaN, infinite or beyond kMaxLength in magnitude; an index
  // outside [0, vertex count); a degenerate triangle (a repeated index, or an area below
  // kZeroAreaSlack times its longest edge squared); a triangle repeated (the same three vertices
  // in any order); a non-manifold edge (one in more than two triangles). Open surfaces (edges in
  // one triangle) are fine, and so are vertices no triangle uses (they are ignored).
  static absl::StatusOr<SurfaceMesh> Create(std::vector<Point3> vertices,
                                            std::vector<MeshTriangle> triangles);

  const std::vector<Point3>& vertices() const { return data_->vertices; }
  const std::vector<MeshTriangle>& triangles() const { return data_->triangles; }
  int64_t triangle_count() const { return static_cast<int64_t>(data_->triangles.size()); }
  Triangle3 triangle(int64_t t) const {
    const MeshTriangle& v = data_->triangles[static_cast<size_t>(t)];
    const std::vector<Point3>& p = data_->vertices;
    return {p[static_cast<size_t>(v[0])], p[static_cast<size_t>(v[1])],
            p[static_cast<size_t>(v[2])]};
  }
  double triangle_area(int64_t t) const { return data_->areas[static_cast<size_t>(t)]; }
  // Total area, the planar measure of S.
  double area() const { return data_->area; }
  // Of the vertices triangles use.
  const Box3& bounding_box() const { return data_->bbox; }
  // Edges in exactly one triangle (0 for a closed surface).
  int64_t boundary_edge_count() const { return data_->boundary_edges; }
  // V - E + F over the vertices triangles use (2 for a sphere, 0 for a torus, 1 for a disk).
  int64_t euler_characteristic() const { return data_->euler; }

 private:
  struct Data {
    std::vector<Point3> vertices;
    std::vector<MeshTriangle> triangles;
    std::vector<double> areas;
    double area = 0;
    Box3 bbox;
    int64_t boundary_edges = 0;
    int64_t euler = 0;
  };
  explicit SurfaceMesh(std::shared_ptr<const Data> data) : data_(std::move(data)) {}
  std::shared_ptr<const Data> data_;  // immutable, shared between copies
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_DOMAIN_SURFACE_MESH_H_

#include "server/engine/domain/surface_mesh.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "server/engine/geometry/geometry.h"
#include "server/engine/geometry/tolerance.h"

namespace disktune {
namespace {

std::string TriangleText(size_t t, const MeshTriangle& v) {
  return absl::StrCat("triangle ", t, " (", v[0], ", ", v[1], ", ", v[2], ")");
}

// (smaller, larger) vertex index of an edge in one 64-bit key, so that edges sort together.
uint64_t EdgeKey(int32_t a, int32_t b) {
  const auto lo = static_cast<uint64_t>(std::min(a, b));
  const auto hi = static_cast<uint64_t>(std::max(a, b));
  return (lo << 32) | hi;
}

}  // namespace

absl::StatusOr<SurfaceMesh> SurfaceMesh::Create(std::vector<Point3> vertices,
                                                std::vector<MeshTriangle> triangles) {
  if (static_cast<int64_t>(vertices.size()) > kMaxSurfaceVertices) {
    return absl::InvalidArgumentError(absl::StrCat("the mesh has ", vertices.size(),
                                                   " vertices; at most ", kMaxSurfaceVertices,
                                                   " are accepted"));
  }
  if (static_cast<int64_t>(triangles.size()) > kMaxSurfaceTriangles) {
    return absl::InvalidArgumentError(absl::StrCat("the mesh has ", triangles.size(),
                                                   " triangles; at most ", kMaxSurfaceTriangles,
                                                   " are accepted"));
  }
  if (triangles.empty()) {
    return absl::InvalidArgumentError("the mesh has no triangle; give at least one");
  }
  for (size_t i = 0; i < vertices.size(); ++i) {
    const Point3& p = vertices[i];
    for (const double c : {p.x, p.y, p.z}) {
      if (!std::isfinite(c) || std::abs(c) > kMaxLength) {
        return absl::InvalidArgumentError(absl::StrCat("vertex ", i, " has the coordinate ", c,
                                                       "; coordinates must be finite and within ",
                                                       kMaxLength, " in magnitude"));
      }
    }
  }
  const auto n = static_cast<int64_t>(vertices.size());
  auto data = std::make_shared<Data>();
  data->areas.reserve(triangles.size());
  std::vector<uint8_t> used(vertices.size(), 0);
  for (size_t t = 0; t < triangles.size(); ++t) {
    const MeshTriangle& v = triangles[t];
    for (int c = 0; c < 3; ++c) {
      if (v[c] < 0 || v[c] >= n) {
        return absl::InvalidArgumentError(
            absl::StrCat(TriangleText(t, v), ": index ", v[c], " is outside [0, ", n, ")"));
      }
    }
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) {
      return absl::InvalidArgumentError(
          absl::StrCat(TriangleText(t, v), " is degenerate: it repeats a vertex"));
    }
    const Point3 a = vertices[static_cast<size_t>(v[0])];
    const Point3 b = vertices[static_cast<size_t>(v[1])];
    const Point3 c = vertices[static_cast<size_t>(v[2])];
    const double longest =
        std::max({SquaredDistance(a, b), SquaredDistance(b, c), SquaredDistance(c, a)});
    const double area = TriangleArea(a, b, c);
    if (!(area > kZeroAreaSlack * longest)) {
      return absl::InvalidArgumentError(
          absl::StrCat(TriangleText(t, v), " is degenerate: its area ", area,
                       " is zero for its size (its vertices are collinear or coincide)"));
    }
    data->areas.push_back(area);
    data->area += area;
    for (int k = 0; k < 3; ++k) used[static_cast<size_t>(v[k])] = 1;
  }
  // Duplicates: the same vertex set in any order.
  {
    std::vector<std::pair<MeshTriangle, size_t>> sorted;
    sorted.reserve(triangles.size());
    for (size_t t = 0; t < triangles.size(); ++t) {
      MeshTriangle key = triangles[t];
      std::sort(key.begin(), key.end());
      sorted.emplace_back(key, t);
    }
    std::sort(sorted.begin(), sorted.end());
    for (size_t i = 1; i < sorted.size(); ++i) {
      if (sorted[i].first == sorted[i - 1].first) {
        const size_t first = sorted[i - 1].second;
        const size_t second = sorted[i].second;
        return absl::InvalidArgumentError(absl::StrCat(TriangleText(second, triangles[second]),
                                                       " repeats ",
                                                       TriangleText(first, triangles[first])));
      }
    }
  }
  // Edges: at most two triangles each.
  int64_t edge_count = 0;
  {
    std::vector<std::pair<uint64_t, size_t>> edges;
    edges.reserve(3 * triangles.size());
    for (size_t t = 0; t < triangles.size(); ++t) {
      const MeshTriangle& v = triangles[t];
      for (int k = 0; k < 3; ++k) edges.emplace_back(EdgeKey(v[k], v[(k + 1) % 3]), t);
    }
    std::sort(edges.begin(), edges.end());
    for (size_t i = 0; i < edges.size();) {
      size_t j = i;
      while (j < edges.size() && edges[j].first == edges[i].first) ++j;
      if (j - i > 2) {
        const auto a = static_cast<int64_t>(edges[i].first >> 32);
        const auto b = static_cast<int64_t>(edges[i].first & 0xffffffffULL);
        return absl::InvalidArgumentError(absl::StrCat(
            "the edge (", a, ", ", b, ") is non-manifold: it lies in ", j - i, " triangles (",
            edges[i].second, ", ", edges[i + 1].second, ", ", edges[i + 2].second,
            (j - i > 3 ? ", ..." : ""), "); an edge may have at most two"));
      }
      if (j - i == 1) ++data->boundary_edges;
      ++edge_count;
      i = j;
    }
  }
  int64_t used_count = 0;
  bool first = true;
  for (size_t i = 0; i < vertices.size(); ++i) {
    if (!used[i]) continue;
    ++used_count;
    if (first) {
      data->bbox = {vertices[i], vertices[i]};
      first = false;
    } else {
      data->bbox.Extend(vertices[i]);
    }
  }
  data->euler = used_count - edge_count + static_cast<int64_t>(triangles.size());
  data->vertices = std::move(vertices);
  data->triangles = std::move(triangles);
  return SurfaceMesh(std::move(data));
}

}  // namespace disktune

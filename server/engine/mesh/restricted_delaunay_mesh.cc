#include "server/engine/mesh/restricted_delaunay_mesh.h"

#include <algorithm>
#include <limits>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "server/engine/base/status_macros.h"
#include "server/engine/geometry/obtuse.h"
#include "server/engine/packing/restricted_voronoi.h"

namespace disktune {

absl::StatusOr<SurfaceTriangleMesh> RestrictedDelaunayMesh(const SurfaceMesh& mesh,
                                                           const SurfacePacking& packing,
                                                           const RunControl& control) {
  const std::vector<Point3>& p = packing.centres;
  const RestrictedVoronoi voronoi(mesh, packing);
  // A centre's restricted Voronoi cell may come in several pieces where S is thinner than the
  // centres' spacing (the cell reaches across a thin part to its other side): only the piece
  // connected (across input edges) to the centre is its cell; the others are left to the next
  // nearest centres (`excluded`, per input triangle), and the cells are clipped again, until
  // every cell is one piece.
  std::vector<std::vector<int32_t>> excluded(static_cast<size_t>(mesh.triangle_count()));
  // (sorted triple, oriented triple): each triple point shows up in each of its three cells.
  std::vector<std::pair<MeshTriangle, MeshTriangle>> found;
  CellPieces pieces(mesh);
  const auto AddTriplePoints = [&](int64_t t, int32_t i, const std::vector<CellVertex>& cell) {
    const Triangle3 tri = mesh.triangle(t);
    const Vector3 normal = Cross(tri.b - tri.a, tri.c - tri.a);
    for (size_t k = 0; k < cell.size(); ++k) {
      const int32_t before = cell[(k + cell.size() - 1) % cell.size()].wall;
      const int32_t after = cell[k].wall;
      // A vertex between two bisectors: the cells of i, before and after meet there.
      if (before < 0 || after < 0 || before == after) continue;
      MeshTriangle oriented{i, before, after};
      const Point3 a = p[static_cast<size_t>(i)], b = p[static_cast<size_t>(before)],
                   c = p[static_cast<size_t>(after)];
      if (Dot(Cross(b - a, c - a), normal) < 0) std::swap(oriented[1], oriented[2]);
      MeshTriangle key = oriented;
      std::sort(key.begin(), key.end());
      found.emplace_back(key, oriented);
    }
  };
  for (int round = 0;; ++round) {
    found.clear();
    pieces.Clear();
    RETURN_IF_ERROR(voronoi.ForEachCell(
        control, &excluded, [&](int64_t t, int32_t i, const std::vector<CellVertex>& cell) {
          if (i < 0) return;
          AddTriplePoints(t, i, cell);
          pieces.Add(t, i, cell);
        }));
    pieces.Resolve([&](int32_t i) { return packing.triangles[static_cast<size_t>(i)]; });
    bool dropped = false;
    if (round < CellPieces::kMaxPieceRounds) {
      // A centre left out of a triangle whose cell now reaches an edge of it from the other side
      // (its neighbours there were left out in turn) is put back: its piece there is connected.
      for (size_t t = 0; t < excluded.size(); ++t) {
        std::vector<int32_t>& out = excluded[t];
        if (out.empty()) continue;
        const size_t before = out.size();
        std::erase_if(out, [&](int32_t i) { return pieces.Reaches(i, static_cast<int64_t>(t)); });
        dropped = dropped || out.size() != before;
      }
      for (const auto& [t, i] : pieces.detached()) {
        excluded[static_cast<size_t>(t)].push_back(i);
        dropped = true;
      }
    }
    if (!dropped) break;
    if (control.ShouldStop()) return control.StopStatus();
  }
  std::sort(found.begin(), found.end(),
            [](const auto& x, const auto& y) { return x.first < y.first; });
  SurfaceTriangleMesh out;
  out.vertices = p;
  for (size_t k = 0; k < found.size(); ++k) {
    if (k == 0 || found[k].first != found[k - 1].first) out.triangles.push_back(found[k].second);
  }
  // Edges: at most two triangles each; none on the boundary of a closed input.
  std::vector<uint64_t> edges;
  edges.reserve(3 * out.triangles.size());
  for (const MeshTriangle& f : out.triangles) {
    for (int e = 0; e < 3; ++e) {
      const auto lo = static_cast<uint64_t>(std::min(f[e], f[(e + 1) % 3]));
      const auto hi = static_cast<uint64_t>(std::max(f[e], f[(e + 1) % 3]));
      edges.push_back((lo << 32) | hi);
    }
  }
  std::sort(edges.begin(), edges.end());
  int64_t edge_count = 0, non_manifold = 0;
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    ++edge_count;
    ++out.edge_count;
    if (j - i == 1) ++out.boundary_edge_count;
    if (j - i > 2) ++non_manifold;
    i = j;
  }
  std::vector<uint8_t> used(p.size(), 0);
  for (const MeshTriangle& f : out.triangles) {
    for (const int32_t v : f) used[static_cast<size_t>(v)] = 1;
  }
  const auto used_count = static_cast<int64_t>(std::count(used.begin(), used.end(), 1));
  out.euler_characteristic = used_count - edge_count + static_cast<int64_t>(out.triangles.size());
  // On a closed surface every cell has triple points, so every centre is a vertex (an empty mesh
  // would otherwise pass for a torus: 0 - 0 + 0).
  const bool closed = mesh.boundary_edge_count() == 0;
  const auto centres = static_cast<int64_t>(p.size());
  if (out.triangles.empty() || non_manifold > 0 ||
      (closed && (out.boundary_edge_count > 0 || used_count < centres)) ||
      out.euler_characteristic != mesh.euler_characteristic()) {
    return absl::FailedPreconditionError(absl::StrCat(
        "the sampling is too coarse for this surface: its restricted Delaunay triangulation (",
        out.triangles.size(), " triangles over ", used_count, " of ", centres, " centres) has ",
        non_manifold, " edges in more than two triangles, ", out.boundary_edge_count,
        " boundary edges", closed ? " on a closed surface" : "", " and Euler characteristic ",
        out.euler_characteristic, " where the input's is ", mesh.euler_characteristic(),
        "; use a smaller radius"));
  }
  return out;
}

MeshQuality SurfaceMeshQuality(const SurfaceTriangleMesh& mesh, double edge_length_unit) {
  MeshQuality q;
  q.vertex_count = static_cast<int64_t>(mesh.vertices.size());
  q.triangle_count = static_cast<int64_t>(mesh.triangles.size());
  q.edge_count = mesh.edge_count;
  q.boundary_edge_count = mesh.boundary_edge_count;
  q.edge_length_unit = edge_length_unit;
  if (mesh.triangles.empty()) return q;
  q.min_angle_deg = 180;
  q.min_edge_length = std::numeric_limits<double>::infinity();
  double min_angle_sum = 0, edge_sum = 0;
  int64_t edges_seen = 0;
  for (const MeshTriangle& f : mesh.triangles) {
    const Point3 a = mesh.vertices[static_cast<size_t>(f[0])];
    const Point3 b = mesh.vertices[static_cast<size_t>(f[1])];
    const Point3 c = mesh.vertices[static_cast<size_t>(f[2])];
    const double angles[3] = {CornerAngleDeg3D(a, b, c), CornerAngleDeg3D(b, c, a),
                              CornerAngleDeg3D(c, a, b)};
    const double smallest = std::min({angles[0], angles[1], angles[2]});
    const double largest = std::max({angles[0], angles[1], angles[2]});
    q.min_angle_deg = std::min(q.min_angle_deg, smallest);
    q.max_angle_deg = std::max(q.max_angle_deg, largest);
    min_angle_sum += smallest;
    if (IsObtuseLargestAngle(largest)) ++q.obtuse_count;
    // Over every triangle side: the extremes are the edges', the mean counts an interior edge
    // from both of its triangles.
    for (int e = 0; e < 3; ++e) {
      const double length = Distance(mesh.vertices[static_cast<size_t>(f[e])],
                                     mesh.vertices[static_cast<size_t>(f[(e + 1) % 3])]);
      q.min_edge_length = std::min(q.min_edge_length, length);
      q.max_edge_length = std::max(q.max_edge_length, length);
      edge_sum += length;
      ++edges_seen;
    }
  }
  q.mean_min_angle_deg = min_angle_sum / static_cast<double>(mesh.triangles.size());
  q.mean_edge_length = edge_sum / static_cast<double>(edges_seen);
  q.l_min = q.min_edge_length / q.max_edge_length;
  return q;
}

}  // namespace disktune

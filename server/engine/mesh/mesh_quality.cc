#include "server/engine/mesh/mesh_quality.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "server/engine/geometry/obtuse.h"

namespace disktune {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Histogram MakeHistogram(double lo, double hi, int bins) {
  Histogram h;
  h.lo = lo;
  h.hi = hi;
  h.counts.assign(bins, 0);
  return h;
}

void Add(Histogram* h, double value) {
  const int bins = static_cast<int>(h->counts.size());
  const double t = (value - h->lo) / (h->hi - h->lo) * bins;
  // NaN-safe clamp: !(t >= 0) catches NaN.
  const int b = !(t >= 0) ? 0 : t >= bins ? bins - 1 : static_cast<int>(t);
  ++h->counts[b];
}

// A neighbour of a vertex in its fan: its index and offset relative to the vertex.
struct Neighbor {
  int32_t index;
  int32_t dx, dy;
  friend bool operator==(const Neighbor&, const Neighbor&) = default;
};

double CircumradiusOf(Point2 a, Point2 b, Point2 c) {
  const double la = Distance(b, c), lb = Distance(c, a), lc = Distance(a, b);
  const double twice_area = std::fabs(Cross(b - a, c - a));
  return twice_area == 0 ? kInf : la * lb * lc / (2 * twice_area);
}

absl::Status Validate(const TriangleMesh& mesh, const MeshQualityOptions& o) {
  if (o.angle_bins < 1 || o.edge_length_bins < 1 || o.aspect_bins < 1) {
    return absl::InvalidArgumentError("histogram bin counts must be at least 1");
  }
  if (!(o.edge_length_range > 0) || !std::isfinite(o.edge_length_range) || !(o.aspect_range > 1) ||
      !std::isfinite(o.aspect_range) || !std::isfinite(o.edge_length_unit)) {
    return absl::InvalidArgumentError(
        "edge_length_range must be finite and > 0, aspect_range finite and > 1, and "
        "edge_length_unit finite");
  }
  if (!mesh.offsets.empty() && mesh.offsets.size() != mesh.triangles.size()) {
    return absl::InvalidArgumentError(absl::StrCat("the mesh has ", mesh.offsets.size(),
                                                   " offset triples for ", mesh.triangles.size(),
                                                   " triangles; give one per triangle or none"));
  }
  if (!mesh.offsets.empty() && !(mesh.period > 0)) {
    return absl::InvalidArgumentError("a mesh with periodic offsets needs a period > 0");
  }
  const int64_t n = static_cast<int64_t>(mesh.vertices.size());
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (const int32_t v : mesh.triangles[t]) {
      if (v < 0 || v >= n) {
        return absl::InvalidArgumentError(
            absl::StrCat("triangle ", t, " has vertex index ", v, " outside [0, ", n, ")"));
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<MeshQuality> ComputeMeshQuality(const TriangleMesh& mesh,
                                               const MeshQualityOptions& options) {
  if (absl::Status s = Validate(mesh, options); !s.ok()) return s;
  const int64_t n = static_cast<int64_t>(mesh.vertices.size());
  const int64_t f = mesh.triangle_count();
  MeshQuality q;
  q.vertex_count = n;
  q.triangle_count = f;
  q.angles = MakeHistogram(0, 180, options.angle_bins);
  q.voronoi_aspects = MakeHistogram(1, options.aspect_range, options.aspect_bins);
  q.voronoi_aspect.assign(n, 0);

  // Incident triangles of each vertex (CSR), for twins and fans.
  std::vector<int64_t> start(n + 1, 0);
  for (const auto& tri : mesh.triangles) {
    for (const int32_t v : tri) ++start[v + 1];
  }
  for (int64_t v = 0; v < n; ++v) start[v + 1] += start[v];
  std::vector<int64_t> corners(start[n]);  // 3 t + k
  {
    std::vector<int64_t> fill(start.begin(), start.end() - 1);
    for (int64_t t = 0; t < f; ++t) {
      for (int k = 0; k < 3; ++k) corners[fill[mesh.triangles[t][k]]++] = 3 * t + k;
    }
  }
  const auto offset_of = [&](int64_t t, int k) -> std::pair<int32_t, int32_t> {
    if (mesh.offsets.empty()) return {0, 0};
    return {mesh.offsets[t][k].x, mesh.offsets[t][k].y};
  };
  // The vertex after (k = +1) or before (k = 2) corner c in its triangle, relative to corner c.
  const auto neighbor = [&](int64_t c, int step) {
    const int64_t t = c / 3;
    const int k = static_cast<int>(c % 3), j = (k + step) % 3;
    const auto [ox, oy] = offset_of(t, k);
    const auto [px, py] = offset_of(t, j);
    return Neighbor{mesh.triangles[t][j], px - ox, py - oy};
  };

  // Angles: every corner, from the unwrapped positions.
  double sum_min_angle = 0;
  q.min_angle_deg = f > 0 ? kInf : 0;
  q.max_angle_deg = 0;
  for (int64_t t = 0; t < f; ++t) {
    const Point2 p[3] = {mesh.corner(t, 0), mesh.corner(t, 1), mesh.corner(t, 2)};
    double smallest = kInf, largest = 0;
    for (int k = 0; k < 3; ++k) {
      const double angle = CornerAngleDeg(p[k], p[(k + 1) % 3], p[(k + 2) % 3]);
      Add(&q.angles, angle);
      smallest = std::min(smallest, angle);
      largest = std::max(largest, angle);
    }
    q.min_angle_deg = std::min(q.min_angle_deg, smallest);
    q.max_angle_deg = std::max(q.max_angle_deg, largest);
    sum_min_angle += smallest;
    if (IsObtuseLargestAngle(largest)) ++q.obtuse_count;
  }
  if (f > 0) q.mean_min_angle_deg = sum_min_angle / f;

  // Edges: the half-edge from corner c to the next corner has a twin iff that neighbour precedes
  // the vertex in one of its triangles. An edge is counted from one side only.
  std::vector<double> lengths;
  lengths.reserve(3 * f / 2 + 16);
  std::vector<Neighbor> prevs;
  for (int64_t v = 0; v < n; ++v) {
    prevs.clear();
    for (int64_t i = start[v]; i < start[v + 1]; ++i) prevs.push_back(neighbor(corners[i], 2));
    bool closed = start[v + 1] > start[v];
    double shortest = kInf, largest_circumradius = 0;
    for (int64_t i = start[v]; i < start[v + 1]; ++i) {
      const int64_t c = corners[i];
      const Neighbor w = neighbor(c, 1);
      const bool twin = std::find(prevs.begin(), prevs.end(), w) != prevs.end();
      const int64_t t = c / 3;
      const int k = static_cast<int>(c % 3);
      const double length = Distance(mesh.corner(t, k), mesh.corner(t, (k + 1) % 3));
      shortest = std::min(shortest, length);
      largest_circumradius =
          std::max(largest_circumradius,
                   CircumradiusOf(mesh.corner(t, 0), mesh.corner(t, 1), mesh.corner(t, 2)));
      if (!twin) {
        closed = false;
        ++q.boundary_edge_count;
        lengths.push_back(length);
      } else if (v < w.index ||
                 (v == w.index && std::make_pair(w.dx, w.dy) > std::make_pair(0, 0))) {
        lengths.push_back(length);
      }
    }
    if (!closed) continue;
    // The previous vertices are the fan's other neighbours; with a closed fan they equal the
    // next ones, so the shortest edge is already among the lengths seen.
    const double aspect = largest_circumradius / (shortest / 2);
    q.voronoi_aspect[v] = aspect;
    ++q.voronoi_cell_count;
    q.mean_voronoi_aspect += aspect;
    q.max_voronoi_aspect = std::max(q.max_voronoi_aspect, aspect);
    Add(&q.voronoi_aspects, aspect);
  }
  if (q.voronoi_cell_count > 0) q.mean_voronoi_aspect /= q.voronoi_cell_count;

  q.edge_count = static_cast<int64_t>(lengths.size());
  if (!lengths.empty()) {
    q.min_edge_length = kInf;
    double sum = 0;
    for (const double l : lengths) {
      q.min_edge_length = std::min(q.min_edge_length, l);
      q.max_edge_length = std::max(q.max_edge_length, l);
      sum += l;
    }
    q.mean_edge_length = sum / lengths.size();
    q.l_min = q.max_edge_length > 0 ? q.min_edge_length / q.max_edge_length : 0;
  }
  q.edge_length_unit = options.edge_length_unit > 0 ? options.edge_length_unit : q.mean_edge_length;
  q.edge_lengths = MakeHistogram(0, options.edge_length_range, options.edge_length_bins);
  if (q.edge_length_unit > 0) {
    for (const double l : lengths) Add(&q.edge_lengths, l / q.edge_length_unit);
  }
  return q;
}

}  // namespace disktune

#include "server/engine/packing/surface_packing_verifier.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "server/engine/geometry/point_grid3.h"
#include "server/engine/geometry/tolerance.h"

namespace disktune {
namespace {

// The part of the convex polygon `in` (in one plane) where Dot(x, n) <= offset.
void ClipByHalfSpace(const std::vector<Point3>& in, Vector3 n, double offset,
                     std::vector<Point3>* out) {
  out->clear();
  const size_t k = in.size();
  for (size_t i = 0; i < k; ++i) {
    const Point3 a = in[i];
    const Point3 b = in[(i + 1) % k];
    const double fa = Dot(a - Point3{}, n) - offset;
    const double fb = Dot(b - Point3{}, n) - offset;
    if (fa <= 0) out->push_back(a);
    if ((fa < 0 && fb > 0) || (fa > 0 && fb < 0)) out->push_back(Lerp(a, b, fa / (fa - fb)));
  }
}

}  // namespace

absl::StatusOr<SurfacePackingStats> VerifySurfacePacking(const SurfaceMesh& mesh,
                                                         const SurfacePacking& packing,
                                                         const RunControl& control) {
  const std::vector<Point3>& p = packing.centres;
  if (packing.triangles.size() != p.size()) {
    return absl::InvalidArgumentError(absl::StrCat("the packing has ", p.size(), " centres but ",
                                                   packing.triangles.size(), " triangles"));
  }
  for (size_t i = 0; i < p.size(); ++i) {
    if (packing.triangles[i] < 0 || packing.triangles[i] >= mesh.triangle_count()) {
      return absl::InvalidArgumentError(absl::StrCat("centre ", i, " is on triangle ",
                                                     packing.triangles[i], ", outside [0, ",
                                                     mesh.triangle_count(), ")"));
    }
  }
  const double r = packing.radius;
  SurfacePackingStats out;
  PackingStats& stats = out.stats;
  stats.disk_count = static_cast<int64_t>(p.size());
  stats.density = static_cast<double>(p.size()) * std::numbers::pi * r * r / 4 / mesh.area();

  PointGrid3 grid(r);
  for (size_t i = 0; i < p.size(); ++i) grid.Insert(static_cast<int32_t>(i), p[i]);

  // Conflicts and the neighbours within 4 r of each centre, nearest first (CSR): a bisector
  // farther than 2 r from p_i cannot cut the part of its cell within 2 r of it.
  std::vector<int64_t> first(p.size() + 1, 0);
  std::vector<std::pair<double, int32_t>> near;
  std::vector<int32_t> neighbours;
  double min_d2 = std::numeric_limits<double>::infinity();
  const double conflict2 = r * r * (1 - kEps) * (1 - kEps);
  for (size_t i = 0; i < p.size(); ++i) {
    if ((i & 4095) == 0 && control.ShouldStop()) return control.StopStatus();
    near.clear();
    grid.ForEachNear(p[i], 4 * r, [&](int32_t j) {
      if (static_cast<size_t>(j) == i) return;
      const double d2 = SquaredDistance(p[i], p[static_cast<size_t>(j)]);
      if (d2 <= 16 * r * r) near.emplace_back(d2, j);
    });
    std::sort(near.begin(), near.end());
    for (const auto& [d2, j] : near) {
      neighbours.push_back(j);
      min_d2 = std::min(min_d2, d2);
      if (static_cast<size_t>(j) > i && d2 < conflict2) ++stats.conflict_count;
    }
    first[i + 1] = static_cast<int64_t>(neighbours.size());
  }
  if (p.size() >= 2 && !std::isfinite(min_d2)) {
    // No two centres within 4 r (separate small components): the closest pair by brute force.
    for (size_t i = 0; i < p.size(); ++i) {
      for (size_t j = i + 1; j < p.size(); ++j)
        min_d2 = std::min(min_d2, SquaredDistance(p[i], p[j]));
    }
  }
  stats.min_distance_ratio = std::sqrt(min_d2) / r;
  stats.conflict_free = stats.conflict_count == 0;

  // Coverage on the restricted Voronoi diagram, triangle by triangle.
  std::vector<int32_t> candidates;
  std::vector<Point3> cell, clipped;
  double max_gap = 0;
  for (int64_t t = 0; t < mesh.triangle_count(); ++t) {
    if ((t & 1023) == 0 && control.ShouldStop()) return control.StopStatus();
    const Triangle3 tri = mesh.triangle(t);
    const Box3 box = tri.Bounds();
    const Point3 mid = Midpoint(box.lo, box.hi);
    const double half =
        0.5 * std::max({box.hi.x - box.lo.x, box.hi.y - box.lo.y, box.hi.z - box.lo.z});
    candidates.clear();
    grid.ForEachNear(mid, half + 2 * r, [&](int32_t i) {
      const Point3 c = p[static_cast<size_t>(i)];
      if (SquaredDistance(c, ClosestPointOnTriangle(c, tri)) <= 4 * r * r) candidates.push_back(i);
    });
    if (candidates.empty()) {
      if (max_gap < 2) {
        max_gap = 2;
        out.max_gap_point = tri.a;
        out.max_gap_triangle = t;
      }
      continue;
    }
    for (const int32_t i : candidates) {
      const Point3 c = p[static_cast<size_t>(i)];
      cell = {tri.a, tri.b, tri.c};
      double reach2 = 0;  // the cell's largest squared distance from c
      for (const Point3& v : cell) reach2 = std::max(reach2, SquaredDistance(v, c));
      for (int64_t k = first[static_cast<size_t>(i)];
           k < first[static_cast<size_t>(i) + 1] && !cell.empty(); ++k) {
        const Point3 q = p[static_cast<size_t>(neighbours[static_cast<size_t>(k)])];
        // The bisector of c and q lies |q - c| / 2 from c: past the cell's reach it cuts nothing.
        if (SquaredDistance(c, q) > 4 * reach2) break;
        const Vector3 n = q - c;
        const double offset =
            0.5 * (Dot(q - Point3{}, q - Point3{}) - Dot(c - Point3{}, c - Point3{}));
        ClipByHalfSpace(cell, n, offset, &clipped);
        cell.swap(clipped);
        reach2 = 0;
        for (const Point3& v : cell) reach2 = std::max(reach2, SquaredDistance(v, c));
      }
      for (const Point3& v : cell) {
        const double gap = Distance(v, c) / r;
        if (gap > max_gap) {
          max_gap = gap;
          out.max_gap_point = v;
          out.max_gap_triangle = t;
        }
      }
    }
  }
  stats.max_gap_ratio = max_gap;
  stats.maximal = max_gap <= 1 + kEps;
  return out;
}

}  // namespace disktune

#include "server/engine/packing/surface_packing_verifier.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "server/engine/base/status_macros.h"
#include "server/engine/geometry/geometry.h"
#include "server/engine/geometry/point_grid3.h"
#include "server/engine/geometry/tolerance.h"
#include "server/engine/packing/restricted_voronoi.h"

namespace disktune {

namespace {

// Coverage, for both sizings: the largest gap_at(v, i, max_gap) over the vertices v of every
// centre i's cells (gap_at may return any value <= max_gap where v cannot raise it), a triangle
// no centre reaches counting as a gap of 2; sets the figures and where the largest gap is.
template <typename GapAt>
absl::Status FindMaxGap(const RestrictedVoronoi& voronoi, const RunControl& control, GapAt&& gap_at,
                        SurfacePackingStats* out) {
  double max_gap = 0;
  const auto offer = [&](double gap, Point3 at, int64_t t) {
    if (!(gap > max_gap)) return;
    max_gap = gap;
    out->max_gap_point = at;
    out->max_gap_triangle = t;
  };
  RETURN_IF_ERROR(
      voronoi.ForEachCell(control, [&](int64_t t, int32_t i, const std::vector<CellVertex>& cell) {
        if (i < 0) {
          offer(2, cell[0].p, t);
          return;
        }
        for (const CellVertex& v : cell) offer(gap_at(v.p, i, max_gap), v.p, t);
      }));
  out->stats.max_gap_ratio = max_gap;
  out->stats.maximal = max_gap <= 1 + kEps;
  return absl::OkStatus();
}

// Variable sizing: conflicts |p_i - p_j| < min(r_i, r_j)(1 - eps), coverage by the power
// function |x - p_i|^2 - r_i^2 on the restricted power diagram (convex on each cell, so largest
// at its vertices), max_gap_ratio as min_i |x - p_i| / r_i at the largest-power candidates (as
// the planar verifier reports it): above 1 + eps iff S is not covered.
absl::StatusOr<SurfacePackingStats> VerifyVariable(const SurfaceMesh& mesh,
                                                   const SurfacePacking& packing,
                                                   const RunControl& control) {
  const std::vector<Point3>& p = packing.centres;
  const std::vector<double>& radii = packing.radii;
  if (radii.size() != p.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("the packing has ", p.size(), " centres but ", radii.size(), " radii"));
  }
  for (size_t i = 0; i < radii.size(); ++i) {
    if (!std::isfinite(radii[i]) || radii[i] < kMinLength || radii[i] > kMaxLength) {
      return absl::InvalidArgumentError(absl::StrCat("centre ", i, " has the radius ", radii[i],
                                                     "; radii must be finite and in [", kMinLength,
                                                     ", ", kMaxLength, "]"));
    }
  }
  SurfacePackingStats out;
  PackingStats& stats = out.stats;
  stats.disk_count = static_cast<int64_t>(p.size());
  double square_sum = 0;
  for (const double r : radii) square_sum += r * r;
  stats.density = std::numbers::pi * square_sum / 4 / mesh.area();

  const RestrictedVoronoi voronoi(mesh, packing);
  const double big = packing.max_radius();
  double min_ratio = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < p.size(); ++i) {
    for (const int32_t j : voronoi.neighbours(i)) {
      const double smaller = std::min(radii[i], radii[static_cast<size_t>(j)]);
      const double d = Distance(p[i], p[static_cast<size_t>(j)]);
      min_ratio = std::min(min_ratio, d / smaller);
      if (static_cast<size_t>(j) > i && d < smaller * (1 - kEps)) ++stats.conflict_count;
    }
  }
  if (p.size() >= 2 && !std::isfinite(min_ratio)) {
    for (size_t i = 0; i < p.size(); ++i) {
      for (size_t j = i + 1; j < p.size(); ++j) {
        min_ratio = std::min(min_ratio, Distance(p[i], p[j]) / std::min(radii[i], radii[j]));
      }
    }
  }
  stats.min_distance_ratio = min_ratio;
  stats.conflict_free = stats.conflict_count == 0;

  // min_j |x - p_j| / r_j near x, by the grid of the neighbour lists' reach (any j below `bound`
  // lies within bound * R of x).
  PointGrid3 grid(big);
  for (size_t i = 0; i < p.size(); ++i) grid.Insert(static_cast<int32_t>(i), p[i]);
  const auto ratio_at = [&](Point3 x, double bound) {
    double best = bound;
    grid.ForEachNear(x, bound * big, [&](int32_t j) {
      best = std::min(best, Distance(x, p[static_cast<size_t>(j)]) / radii[static_cast<size_t>(j)]);
    });
    return best;
  };
  RETURN_IF_ERROR(FindMaxGap(
      voronoi, control,
      [&](Point3 v, int32_t i, double max_gap) {
        // An upper bound of the ratio at v (the power owner's), exact to 2 (beyond, the cell may
        // not be exact): refined by the nearby centres when it would raise the maximum.
        const double bound =
            std::min(Distance(v, p[static_cast<size_t>(i)]) / radii[static_cast<size_t>(i)], 2.0);
        return bound <= max_gap ? bound : ratio_at(v, bound);
      },
      &out));
  return out;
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
  if (packing.variable()) return VerifyVariable(mesh, packing, control);
  const double r = packing.radius;
  SurfacePackingStats out;
  PackingStats& stats = out.stats;
  stats.disk_count = static_cast<int64_t>(p.size());
  stats.density = static_cast<double>(p.size()) * std::numbers::pi * r * r / 4 / mesh.area();

  const RestrictedVoronoi voronoi(mesh, packing);
  double min_d2 = std::numeric_limits<double>::infinity();
  const double conflict2 = r * r * (1 - kEps) * (1 - kEps);
  for (size_t i = 0; i < p.size(); ++i) {
    for (const int32_t j : voronoi.neighbours(i)) {
      const double d2 = SquaredDistance(p[i], p[static_cast<size_t>(j)]);
      min_d2 = std::min(min_d2, d2);
      if (static_cast<size_t>(j) > i && d2 < conflict2) ++stats.conflict_count;
    }
  }
  if (p.size() >= 2 && !std::isfinite(min_d2)) {
    // No two centres within 4 r (separate small components): the closest pair by brute force.
    for (size_t i = 0; i < p.size(); ++i) {
      for (size_t j = i + 1; j < p.size(); ++j) {
        min_d2 = std::min(min_d2, SquaredDistance(p[i], p[j]));
      }
    }
  }
  stats.min_distance_ratio = std::sqrt(min_d2) / r;
  stats.conflict_free = stats.conflict_count == 0;

  // Coverage: the largest distance from a cell vertex to its centre, over r.
  RETURN_IF_ERROR(FindMaxGap(
      voronoi, control,
      [&](Point3 v, int32_t i, double) { return Distance(v, p[static_cast<size_t>(i)]) / r; },
      &out));
  return out;
}

}  // namespace disktune

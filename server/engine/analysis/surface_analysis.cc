#include "server/engine/analysis/surface_analysis.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>
#include <numbers>
#include <utility>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"
#include "server/engine/base/status_macros.h"
#include "server/engine/geometry/point_grid3.h"
#include "server/engine/geometry/tolerance.h"

namespace disktune {
namespace {

constexpr int32_t kPollCentres = 512;

PointGrid3 GridOf(const std::vector<Point3>& points, double cell_side) {
  PointGrid3 grid(cell_side);
  for (size_t i = 0; i < points.size(); ++i) grid.Insert(static_cast<int32_t>(i), points[i]);
  return grid;
}

// Calls visit(id) for a superset of the points within `reach` of p: the grid's cells meeting
// the cube around p, or every point once that cube spans more cells than there are points.
template <typename Visit>
void ForEachCandidate(const PointGrid3& grid, size_t count, Point3 p, double reach, Visit&& visit) {
  const double span = 2 * reach / grid.cell_side() + 2;
  if (span * span * span <= static_cast<double>(count)) {
    grid.ForEachNear(p, reach, visit);
  } else {
    for (size_t i = 0; i < count; ++i) visit(static_cast<int32_t>(i));
  }
}

// The edges in one triangle only, as segments.
std::vector<std::pair<Point3, Point3>> BoundaryEdges(const SurfaceMesh& mesh) {
  absl::flat_hash_map<std::pair<int32_t, int32_t>, int> uses;
  for (const MeshTriangle& t : mesh.triangles()) {
    for (int k = 0; k < 3; ++k) {
      const int32_t a = t[k], b = t[(k + 1) % 3];
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  }
  std::vector<std::pair<Point3, Point3>> edges;
  const std::vector<Point3>& v = mesh.vertices();
  for (const auto& [edge, count] : uses) {
    if (count == 1) {
      edges.emplace_back(v[static_cast<size_t>(edge.first)], v[static_cast<size_t>(edge.second)]);
    }
  }
  return edges;
}

// Which centres are farther than `reach` from every boundary edge (all of them on a closed
// surface): a grid of the edges' midpoints, each edge checked exactly when its midpoint is
// within reach + the longest half-edge.
std::vector<bool> InnerCentres(const SurfaceMesh& mesh, const std::vector<Point3>& centres,
                               double reach) {
  std::vector<bool> inner(centres.size(), true);
  if (mesh.boundary_edge_count() == 0) return inner;
  const std::vector<std::pair<Point3, Point3>> edges = BoundaryEdges(mesh);
  double half = 0;
  std::vector<Point3> midpoints;
  midpoints.reserve(edges.size());
  for (const auto& [a, b] : edges) {
    midpoints.push_back(Midpoint(a, b));
    half = std::max(half, 0.5 * Distance(a, b));
  }
  const PointGrid3 grid =
      GridOf(midpoints, std::max(reach + half, mesh.bounding_box().Diagonal() * 1e-9));
  for (size_t i = 0; i < centres.size(); ++i) {
    grid.ForEachNear(centres[i], reach + half, [&](int32_t e) {
      const auto& [a, b] = edges[static_cast<size_t>(e)];
      if (inner[i] && SquaredDistanceToSegment(centres[i], a, b) <= reach * reach) {
        inner[i] = false;
      }
    });
  }
  return inner;
}

}  // namespace

absl::StatusOr<RadialDistribution> ComputeSurfaceRadialDistribution(
    const SurfaceMesh& mesh, const SurfacePacking& packing,
    const RadialDistributionOptions& options, const RunControl& control) {
  RETURN_IF_ERROR(CheckRadialDistributionOptions(options));
  const std::vector<Point3>& centres = packing.centres;
  const auto n = static_cast<int64_t>(centres.size());
  if (n < 2) {
    return absl::FailedPreconditionError(
        absl::StrCat("the radial distribution needs at least 2 disks, the packing has ", n));
  }
  const double area = mesh.area();
  const double d_hex = HexagonalSpacing(area, n);
  const double reach = options.max_distance * d_hex;
  const double diagonal = mesh.bounding_box().Diagonal();
  // No two points of the surface are farther apart than the diagonal; past it the work is all
  // pairs for nothing.
  if (reach > diagonal * (1 + kRoundOff)) {
    return absl::FailedPreconditionError(
        absl::StrCat("the radial distribution up to ", options.max_distance, " d_hex = ", reach,
                     " exceeds the surface's bounding-box diagonal (", diagonal, ") with ", n,
                     " disks; ask for a max distance of at most ", diagonal / d_hex, " d_hex"));
  }
  const std::vector<bool> inner = InnerCentres(mesh, centres, reach);
  if (control.ShouldStop()) return control.StopStatus();
  const PointGrid3 grid = GridOf(centres, reach);
  const int bins = options.bins;
  const double bin_width = reach / bins;
  std::vector<int64_t> counts(static_cast<size_t>(bins), 0);
  int64_t references = 0;
  for (int32_t i = 0; i < n; ++i) {
    if (i % kPollCentres == 0 && control.ShouldStop()) return control.StopStatus();
    if (!inner[static_cast<size_t>(i)]) continue;
    ++references;
    const Point3 p = centres[static_cast<size_t>(i)];
    grid.ForEachNear(p, reach, [&](int32_t j) {
      if (j == i) return;
      const int k = static_cast<int>(Distance(p, centres[static_cast<size_t>(j)]) / bin_width);
      if (k < bins) ++counts[static_cast<size_t>(k)];  // reach and beyond fall out
    });
  }
  if (references == 0) {
    return absl::FailedPreconditionError(absl::StrCat(
        "no disk lies farther than ", options.max_distance, " d_hex (= ", reach,
        ") from the surface's boundary, so the border estimator of the radial distribution has "
        "no reference disk; ask for a smaller max distance"));
  }
  RadialDistribution out;
  out.hex_spacing = d_hex;
  out.reference_count = references;
  out.distance.resize(static_cast<size_t>(bins));
  out.value.resize(static_cast<size_t>(bins));
  const double pair_density = static_cast<double>(references) * static_cast<double>(n - 1) / area;
  for (int k = 0; k < bins; ++k) {
    const double lo = k * bin_width, hi = (k + 1) * bin_width;
    out.distance[static_cast<size_t>(k)] = (k + 0.5) * options.max_distance / bins;
    out.value[static_cast<size_t>(k)] = static_cast<double>(counts[static_cast<size_t>(k)]) /
                                        (pair_density * std::numbers::pi * (hi * hi - lo * lo));
  }
  return out;
}

absl::StatusOr<double> SurfaceMeanLocalPsi6(const SurfaceMesh& mesh, const SurfacePacking& packing,
                                            const RunControl& control) {
  const std::vector<Point3>& centres = packing.centres;
  const auto n = static_cast<int64_t>(centres.size());
  if (n < 7) return absl::FailedPreconditionError("psi6 needs at least 7 disks");
  // Cells of the spacing d_hex or 2 r, whichever is larger (any set of centres, not only
  // packings, keeps the grid about a point a cell or sparser).
  const double spacing =
      std::max({2 * packing.max_radius(), HexagonalSpacing(mesh.area(), n), kTinyLength});
  const double diagonal = mesh.bounding_box().Diagonal();
  const PointGrid3 grid = GridOf(centres, spacing);
  struct Near {
    double d2;
    Vector3 d;
  };
  std::vector<Near> near;
  double local_sum = 0;
  for (int32_t j = 0; j < n; ++j) {
    if (j % kPollCentres == 0 && control.ShouldStop()) return control.StopStatus();
    const Point3 p = centres[static_cast<size_t>(j)];
    // In a maximal packing the 6 nearest lie within a few radii; widen until 6 are found.
    for (double reach = 1.25 * spacing;; reach *= 2) {
      near.clear();
      ForEachCandidate(grid, centres.size(), p, reach, [&](int32_t k) {
        const Vector3 d = centres[static_cast<size_t>(k)] - p;
        if (k != j && SquaredLength(d) <= reach * reach) near.push_back({SquaredLength(d), d});
      });
      if (near.size() >= 6 || reach > 2 * diagonal) break;
    }
    if (near.size() < 6) return absl::FailedPreconditionError("fewer than 6 neighbours found");
    std::partial_sort(near.begin(), near.begin() + 6, near.end(),
                      [](const Near& a, const Near& b) { return a.d2 < b.d2; });
    // The tangent plane: that of the input triangle under the centre, any direction of it.
    const Triangle3 t = mesh.triangle(packing.triangles[static_cast<size_t>(j)]);
    const Vector3 normal = Cross(t.b - t.a, t.c - t.a);
    const Vector3 e1 = (1 / Length(t.b - t.a)) * (t.b - t.a);
    const Vector3 e2 = (1 / Length(normal)) * Cross(normal, e1);
    std::complex<double> psi = 0;
    for (int k = 0; k < 6; ++k) {
      psi += std::polar(1.0, 6 * std::atan2(Dot(near[static_cast<size_t>(k)].d, e2),
                                            Dot(near[static_cast<size_t>(k)].d, e1)));
    }
    local_sum += std::abs(psi / 6.0);
  }
  return local_sum / static_cast<double>(n);
}

}  // namespace disktune

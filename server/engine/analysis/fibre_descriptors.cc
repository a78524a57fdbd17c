#include "server/engine/analysis/fibre_descriptors.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include "absl/strings/str_cat.h"
#include "server/engine/mesh/delaunay_mesh.h"

namespace disktune {
namespace {

constexpr int32_t kPollCenters = 512;

// The area of the disk of radius r at the origin with x <= a and y <= b.
double QuadrantArea(double r, double a, double b) {
  if (b <= -r || a <= -r) return 0;
  a = std::min(a, r);
  // G' = sqrt(r^2 - x^2).
  const auto g = [r](double x) {
    x = std::clamp(x, -r, r);
    return 0.5 * (x * std::sqrt(std::max(0.0, r * r - x * x)) + r * r * std::asin(x / r));
  };
  // The integral over [p, q] (empty when q <= p) of the chord below b: 2 s(x) where the whole
  // chord lies below b, b + s(x) where b cuts it, 0 where it lies above.
  const auto whole = [&](double p, double q) { return q > p ? 2 * (g(q) - g(p)) : 0.0; };
  const auto cut = [&](double p, double q) { return q > p ? g(q) - g(p) + b * (q - p) : 0.0; };
  if (b >= r) return whole(-r, a);
  const double xb = std::sqrt(r * r - b * b);
  if (b >= 0) {
    return whole(-r, std::min(a, -xb)) + cut(-xb, std::min(a, xb)) + whole(xb, a);
  }
  return cut(-xb, std::min(a, xb));
}

NeighbourDistances Summarise(int k, const std::vector<double>& d, double hi, int bins) {
  NeighbourDistances out;
  out.k = k;
  out.histogram.lo = 0;
  out.histogram.hi = hi;
  out.histogram.counts.assign(bins, 0);
  out.min = d.empty() ? 0 : d[0];
  double sum = 0, sum2 = 0;
  for (const double v : d) {
    sum += v;
    sum2 += v * v;
    out.min = std::min(out.min, v);
    out.max = std::max(out.max, v);
    out.histogram.counts[std::clamp(static_cast<int>(v / hi * bins), 0, bins - 1)]++;
  }
  const double n = static_cast<double>(d.size());
  out.mean = sum / n;
  out.sd = std::sqrt(std::max(0.0, sum2 / n - out.mean * out.mean));
  return out;
}

}  // namespace

double DiskBoxIntersectionArea(Point2 c, double r, const Box2& box) {
  const double x0 = box.lo.x - c.x, x1 = box.hi.x - c.x, y0 = box.lo.y - c.y, y1 = box.hi.y - c.y;
  return QuadrantArea(r, x1, y1) - QuadrantArea(r, x0, y1) - QuadrantArea(r, x1, y0) +
         QuadrantArea(r, x0, y0);
}

absl::StatusOr<FibreDescriptors> ComputeFibreDescriptors(const Packing& packing,
                                                         const FibreDescriptorOptions& options,
                                                         const RunControl& control) {
  const Domain& domain = packing.domain();
  if (!domain.periodic()) {
    return absl::FailedPreconditionError(
        "the fibre descriptors use periodic distances and are defined on the periodic square "
        "only; this packing's domain is a polygon");
  }
  const double r = options.fibre_radius;
  const double side = domain.side();
  if (!(std::isfinite(r) && r > 0 && 4 * r < side)) {
    return absl::InvalidArgumentError(
        absl::StrCat("the fibre radius must be finite, > 0 and under a quarter of the torus side ",
                     side, ", got ", r));
  }
  for (const int bins : {options.distance_bins, options.ripley_steps, options.orientation_bins,
                         options.voronoi_bins}) {
    if (bins < 1 || bins > 100000) {
      return absl::InvalidArgumentError(
          absl::StrCat("the descriptors' bin counts must be in [1, 100000], got ", bins));
    }
  }
  double ripley_max = options.ripley_max_distance;
  if (ripley_max == 0) ripley_max = std::min(10 * r, side / 2);
  if (!(std::isfinite(ripley_max) && ripley_max > 0 && ripley_max <= side / 2)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "Ripley's K needs a max distance in (0, side / 2 = ", side / 2, "], got ", ripley_max));
  }
  for (const double w : options.window_diameters) {
    if (!(std::isfinite(w) && w > 0)) {
      return absl::InvalidArgumentError(
          absl::StrCat("window sides must be finite and > 0 fibre diameters, got ", w));
    }
  }
  const int64_t n = packing.size();
  if (n < 4) {
    return absl::FailedPreconditionError(absl::StrCat(
        "the fibre descriptors need at least 4 fibres (three neighbours each), the packing has ",
        n));
  }
  const double area = domain.area();
  FibreDescriptors out;
  out.fibre_count = n;
  out.fibre_radius = r;
  out.volume_fraction = static_cast<double>(n) * std::numbers::pi * r * r / area;

  // Nearest neighbours and their direction, and the pairs for Ripley's K.
  std::array<std::vector<double>, 3> nearest;
  for (auto& v : nearest) v.reserve(static_cast<size_t>(n));
  std::vector<int64_t> pair_counts(options.ripley_steps, 0);
  const double step = ripley_max / options.ripley_steps;
  out.orientation.lo = 0;
  out.orientation.hi = 180;
  out.orientation.counts.assign(options.orientation_bins, 0);
  std::complex<double> axial_sum = 0;
  std::vector<std::pair<double, Vector2>> found;
  for (int32_t i = 0; i < n; ++i) {
    if (i % kPollCenters == 0 && control.ShouldStop()) return control.StopStatus();
    const Point2 p = packing.center(i);
    double reach = 2 * packing.max_radius();
    for (;;) {
      found.clear();
      packing.ForEachWithin(p, reach, [&](int32_t j, Vector2 d) {
        if (j != i) found.push_back({SquaredLength(d), d});
      });
      if (found.size() >= 3) break;
      if (reach >= side / 2) {
        return absl::FailedPreconditionError(
            absl::StrCat("fibre ", i,
                         " has fewer than three neighbours within half the torus side; the "
                         "descriptors need more fibres"));
      }
      reach = std::min(2 * reach, side / 2);
    }
    std::partial_sort(found.begin(), found.begin() + 3, found.end(),
                      [](const auto& a, const auto& b) { return a.first < b.first; });
    for (int k = 0; k < 3; ++k) nearest[k].push_back(std::sqrt(found[k].first));
    double theta = std::atan2(found[0].second.y, found[0].second.x) * 180 / std::numbers::pi;
    if (theta < 0) theta += 180;
    if (theta >= 180) theta -= 180;
    out.orientation.counts[std::clamp(static_cast<int>(theta / 180 * options.orientation_bins), 0,
                                      options.orientation_bins - 1)]++;
    axial_sum += std::polar(1.0, 2 * theta * std::numbers::pi / 180);
    packing.ForEachWithin(p, ripley_max, [&](int32_t j, Vector2 d) {
      if (j == i) return;
      const int k = static_cast<int>(Length(d) / step);
      if (k < options.ripley_steps) ++pair_counts[k];
    });
  }
  for (int k = 0; k < 3; ++k) {
    out.nearest[k] = Summarise(k + 1, nearest[k], 6 * r, options.distance_bins);
  }
  out.orientation_order = std::abs(axial_sum) / static_cast<double>(n);
  const double expected = static_cast<double>(n) / options.orientation_bins;
  for (const int64_t c : out.orientation.counts) {
    out.orientation_chi_square += (c - expected) * (c - expected) / expected;
  }
  int64_t cumulative = 0;
  const double k_scale = area / (static_cast<double>(n) * static_cast<double>(n - 1));
  for (int k = 0; k < options.ripley_steps; ++k) {
    cumulative += pair_counts[k];
    const double t = (k + 1) * step;
    const double value = k_scale * static_cast<double>(cumulative);
    out.ripley_distance.push_back(t);
    out.ripley_k.push_back(value);
    out.ripley_l_minus_r.push_back(std::sqrt(value / std::numbers::pi) - t);
  }

  // Voronoi cells from the periodic Delaunay triangulation: the cell of v is the union, over
  // its triangles, of the quadrilaterals v, edge midpoint, circumcentre, edge midpoint (signed,
  // so that obtuse triangles add up right).
  absl::StatusOr<TriangleMesh> mesh = DelaunayMesh(packing, control);
  if (!mesh.ok()) return mesh.status();
  std::vector<double> cell(static_cast<size_t>(n), 0.0);
  const auto signed_area = [](Point2 a, Point2 b, Point2 c) { return 0.5 * Cross(b - a, c - a); };
  const auto mid = [](Point2 a, Point2 b) { return Point2{(a.x + b.x) / 2, (a.y + b.y) / 2}; };
  for (int64_t t = 0; t < mesh->triangle_count(); ++t) {
    const Point2 a = mesh->corner(t, 0), b = mesh->corner(t, 1), c = mesh->corner(t, 2);
    const Vector2 ab = b - a, ac = c - a;
    const double d = 2 * Cross(ab, ac);
    const Point2 o{a.x + (ac.y * SquaredLength(ab) - ab.y * SquaredLength(ac)) / d,
                   a.y + (ab.x * SquaredLength(ac) - ac.x * SquaredLength(ab)) / d};
    const Point2 corners[3] = {a, b, c};
    for (int k = 0; k < 3; ++k) {
      const Point2 v = corners[k], next = corners[(k + 1) % 3], prev = corners[(k + 2) % 3];
      cell[mesh->triangles[t][k]] +=
          signed_area(v, mid(v, next), o) + signed_area(v, o, mid(prev, v));
    }
  }
  out.voronoi_mean_area = area / static_cast<double>(n);
  out.voronoi_area.lo = 0;
  out.voronoi_area.hi = 2;
  out.voronoi_area.counts.assign(options.voronoi_bins, 0);
  double sum2 = 0;
  for (const double a : cell) {
    out.voronoi_area_total += a;
    const double rel = a / out.voronoi_mean_area;
    sum2 += (rel - 1) * (rel - 1);
    out.voronoi_area.counts[std::clamp(static_cast<int>(rel / 2 * options.voronoi_bins), 0,
                                       options.voronoi_bins - 1)]++;
  }
  out.voronoi_area_cv = std::sqrt(sum2 / static_cast<double>(n));

  // The local volume fraction: each fibre's exact area in each window it reaches.
  for (const double diameters : options.window_diameters) {
    const int64_t m = std::llround(side / (diameters * 2 * r));
    if (m < 2) continue;
    const double w = side / static_cast<double>(m);
    std::vector<double> covered(static_cast<size_t>(m * m), 0.0);
    for (int32_t i = 0; i < n; ++i) {
      if (i % kPollCenters == 0 && control.ShouldStop()) return control.StopStatus();
      const Point2 p = packing.center(i);
      const auto lo_x = static_cast<int64_t>(std::floor((p.x - r) / w));
      const auto hi_x = static_cast<int64_t>(std::floor((p.x + r) / w));
      const auto lo_y = static_cast<int64_t>(std::floor((p.y - r) / w));
      const auto hi_y = static_cast<int64_t>(std::floor((p.y + r) / w));
      for (int64_t iy = lo_y; iy <= hi_y; ++iy) {
        for (int64_t ix = lo_x; ix <= hi_x; ++ix) {
          const Box2 box{{ix * w, iy * w}, {(ix + 1) * w, (iy + 1) * w}};
          covered[((iy % m + m) % m) * m + (ix % m + m) % m] += DiskBoxIntersectionArea(p, r, box);
        }
      }
    }
    LocalVolumeFraction local;
    local.window_diameters = diameters;
    local.window_side = w;
    local.window_count = m * m;
    local.min = 1;
    double sum = 0, squares = 0;
    for (const double c : covered) {
      const double vf = c / (w * w);
      sum += vf;
      squares += vf * vf;
      local.min = std::min(local.min, vf);
      local.max = std::max(local.max, vf);
    }
    const double count = static_cast<double>(covered.size());
    local.mean = sum / count;
    local.sd = std::sqrt(std::max(0.0, squares / count - local.mean * local.mean));
    out.local_volume_fraction.push_back(local);
  }
  return out;
}

}  // namespace disktune

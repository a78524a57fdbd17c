#include "server/engine/analysis/point_set_distance3.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "server/engine/geometry/point_grid3.h"

namespace disktune {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Nearest-point queries over a fixed set: a PointGrid3 of cells holding about two points each
// (the set is taken to spread over a surface in its box), searched in cubes of doubling half-side
// until the nearest point found lies within the cube's half-side (every point outside is farther).
// Once a cube would span more cells than the set has points, the whole set is scanned instead.
class NearestPoints3 {
 public:
  explicit NearestPoints3(std::span<const Point3> points)
      : points_(points), grid_(CellSide(points)) {
    for (size_t i = 0; i < points.size(); ++i) grid_.Insert(static_cast<int32_t>(i), points[i]);
  }

  double SquaredDistanceToNearest(Point3 q) const {
    const double side = grid_.cell_side();
    const double cells_cap = static_cast<double>(points_.size());
    for (double half = side;; half *= 2) {
      // The cube [q - half, q + half] meets at most (2 half / side + 2)^3 cells.
      const double span = 2 * half / side + 2;
      if (span * span * span > cells_cap) break;
      double best = kInf;
      grid_.ForEachNear(q, half, [&](int32_t id) {
        best = std::min(best, SquaredDistance(q, points_[static_cast<size_t>(id)]));
      });
      if (best <= half * half) return best;
    }
    double best = kInf;
    for (const Point3& p : points_) best = std::min(best, SquaredDistance(q, p));
    return best;
  }

 private:
  // sqrt(2 A / n) for A a surface's area estimated from the box (half its faces' total area),
  // floored so that a flat, straight or single-point set still gets a positive side.
  static double CellSide(std::span<const Point3> points) {
    Box3 box{points[0], points[0]};
    for (const Point3& p : points) box.Extend(p);
    const double w = box.hi.x - box.lo.x, h = box.hi.y - box.lo.y, d = box.hi.z - box.lo.z;
    const double n = static_cast<double>(points.size());
    const double area = w * h + h * d + d * w;
    const double diagonal = box.Diagonal();
    const double side = std::max({std::sqrt(2 * area / n), 2 * diagonal / n, 1e-9 * diagonal});
    return side > 0 && std::isfinite(side) ? side : 1.0;
  }

  std::span<const Point3> points_;
  PointGrid3 grid_;
};

absl::Status CheckSet(std::span<const Point3> s, const char* name) {
  if (s.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("point set ", name, " is empty; distances need a point in each set"));
  }
  if (s.size() > static_cast<size_t>(std::numeric_limits<int32_t>::max())) {
    return absl::InvalidArgumentError(
        absl::StrCat("point set ", name, " has ", s.size(), " points, over 2^31 - 1"));
  }
  for (size_t i = 0; i < s.size(); ++i) {
    if (!std::isfinite(s[i].x) || !std::isfinite(s[i].y) || !std::isfinite(s[i].z)) {
      return absl::InvalidArgumentError(
          absl::StrCat("point ", i, " of set ", name, " is not finite; give finite coordinates"));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<DirectedDistance> Directed(std::span<const Point3> from, std::span<const Point3> to,
                                          const RunControl& control) {
  const NearestPoints3 nearest(to);
  double max2 = 0, sum2 = 0;
  for (size_t i = 0; i < from.size(); ++i) {
    if (control.ShouldStopAt(static_cast<int64_t>(i))) return control.StopStatus();
    const double d2 = nearest.SquaredDistanceToNearest(from[i]);
    max2 = std::max(max2, d2);
    sum2 += d2;
  }
  return DirectedDistance{std::sqrt(max2), std::sqrt(sum2 / static_cast<double>(from.size()))};
}

}  // namespace

absl::StatusOr<PointSetDistance> ComputePointSetDistance3(std::span<const Point3> a,
                                                          std::span<const Point3> b,
                                                          double diagonal,
                                                          const RunControl& control) {
  if (absl::Status s = CheckSet(a, "a"); !s.ok()) return s;
  if (absl::Status s = CheckSet(b, "b"); !s.ok()) return s;
  if (!std::isfinite(diagonal) || diagonal < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("the bounding-box diagonal must be finite and >= 0, got ", diagonal));
  }
  if (control.ShouldStop()) return control.StopStatus();
  const absl::StatusOr<DirectedDistance> ab = Directed(a, b, control);
  if (!ab.ok()) return ab.status();
  const absl::StatusOr<DirectedDistance> ba = Directed(b, a, control);
  if (!ba.ok()) return ba.status();
  PointSetDistance d;
  d.a_to_b = *ab;
  d.b_to_a = *ba;
  d.hausdorff = std::max(ab->max, ba->max);
  const double na = static_cast<double>(a.size()), nb = static_cast<double>(b.size());
  d.rms = std::sqrt((ab->rms * ab->rms * na + ba->rms * ba->rms * nb) / (na + nb));
  d.diagonal = diagonal;
  return d;
}

}  // namespace disktune

#include "server/engine/nonobtuse/sharp_corners.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "server/engine/geometry/tolerance.h"

namespace disktune {
namespace {

constexpr double kDegPerRad = 180 / std::numbers::pi;

// Nodes a side of the square around a corner on which the sizing is evaluated; between nodes the
// 1-Lipschitz bound (SizingFunction::BindTo checks it) widens the extremes by half a diagonal.
constexpr int kRadiusNodes = 17;

bool HasPinnedDiskAt(const Packing& packing, Point2 p) {
  bool found = false;
  packing.ForEachWithin(p, kEps * packing.max_radius(), [&](int32_t j, Vector2) {
    found = found || (packing.pinned(j) && packing.center(j) == p);
  });
  return found;
}

// Whether a boundary edge other than the two ending at ring vertex v comes within `dist` of it.
bool OtherBoundaryWithin(const Domain& domain, Point2 v, double dist) {
  std::vector<int32_t> edges;
  domain.EdgesWithin(v, dist, &edges);
  return std::any_of(edges.begin(), edges.end(), [&](int32_t k) {
    const Segment2& s = domain.boundary()[static_cast<size_t>(k)];
    return s.a != v && s.b != v;
  });
}

}  // namespace

double CounterClockwiseAngleDeg(Vector2 from, Vector2 to) {
  const double angle = std::atan2(Cross(from, to), Dot(from, to)) * kDegPerRad;
  return angle <= 0 ? angle + 360 : angle;
}

double InteriorAngleDeg(const Ring& ring, size_t i) {
  const size_t n = ring.size();
  const Point2 v = ring[i];
  return CounterClockwiseAngleDeg(ring[(i + 1) % n] - v, ring[(i + n - 1) % n] - v);
}

void SizingRangeNear(const SizingFunction& sizing, Point2 p, double reach, double* r_min,
                     double* r_max) {
  if (sizing.uniform()) {
    *r_min = sizing.min_radius();
    *r_max = sizing.max_radius();
    return;
  }
  const double step = 2 * reach / (kRadiusNodes - 1);
  const double between = step * std::numbers::sqrt2 / 2;  // a point's distance to its nearest node
  double lo = sizing.max_radius();
  double hi = sizing.min_radius();
  for (int a = 0; a < kRadiusNodes; ++a) {
    for (int b = 0; b < kRadiusNodes; ++b) {
      const double r = sizing.Radius({p.x - reach + a * step, p.y - reach + b * step});
      lo = std::min(lo, r);
      hi = std::max(hi, r);
    }
  }
  *r_min = std::max(sizing.min_radius(), lo - between);
  *r_max = std::min(sizing.max_radius(), hi + between);
}

std::vector<SharpCorner> CornersForcingObtuse(const Packing& packing) {
  std::vector<SharpCorner> corners;
  const Domain& domain = packing.domain();
  const SizingFunction& sizing = packing.sizing();
  for (const Polygon& polygon : domain.polygons()) {
    for (const Ring& ring : polygon.rings) {
      for (size_t i = 0; i < ring.size(); ++i) {
        const double angle = InteriorAngleDeg(ring, i);
        if (angle >= 30) continue;  // no sizing bounds an angle above asin(1/2)
        if (!HasPinnedDiskAt(packing, ring[i])) continue;  // a corner cut off by a chord
        if (OtherBoundaryWithin(domain, ring[i], kSharpCornerClearRadii * sizing.max_radius())) {
          continue;
        }
        double r_min = 0, r_max = 0;
        SizingRangeNear(sizing, ring[i], 2 * sizing.max_radius(), &r_min, &r_max);
        const double bound = std::asin(r_min * (1 - kEps) / (2 * r_max * (1 + kEps))) * kDegPerRad;
        if (angle < bound) corners.push_back({ring[i], angle, bound});
      }
    }
  }
  return corners;
}

}  // namespace disktune

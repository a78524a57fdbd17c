#include "server/engine/nonobtuse/sharp_corners.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace disktune {
namespace {

constexpr double kDegPerRad = 180 / std::numbers::pi;

// Samples a side of the square around a corner in which the radii are taken: enough for the
// smooth sizings (radial, linear, grid), whose extremes over a disk lie near its rim.
constexpr int kRadiusSamples = 16;

}  // namespace

double InteriorAngleDeg(const Ring& ring, size_t i) {
  const size_t n = ring.size();
  const Point2 v = ring[i];
  const Vector2 out = ring[(i + 1) % n] - v;
  const Vector2 in = ring[(i + n - 1) % n] - v;
  // Counter-clockwise from the outgoing edge to the incoming one: the side the domain is on.
  const double angle = std::atan2(Cross(out, in), Dot(out, in)) * kDegPerRad;
  return angle < 0 ? angle + 360 : angle;
}

std::vector<SharpCorner> CornersForcingObtuse(const Domain& domain, const SizingFunction& sizing) {
  std::vector<SharpCorner> corners;
  const double reach = 2 * sizing.max_radius();
  for (const Polygon& polygon : domain.polygons()) {
    for (const Ring& ring : polygon.rings) {
      for (size_t i = 0; i < ring.size(); ++i) {
        const double angle = InteriorAngleDeg(ring, i);
        if (angle >= 30) continue;  // no sizing bounds an angle above asin(1/2)
        double r_min = sizing.Radius(ring[i]);
        double r_max = r_min;
        for (int a = 0; a <= kRadiusSamples; ++a) {
          for (int b = 0; b <= kRadiusSamples; ++b) {
            const Vector2 d{reach * (2.0 * a / kRadiusSamples - 1),
                            reach * (2.0 * b / kRadiusSamples - 1)};
            const Point2 p = ring[i] + d;
            if (SquaredLength(d) > reach * reach || !domain.Contains(p)) continue;
            const double r = sizing.Radius(p);
            r_min = std::min(r_min, r);
            r_max = std::max(r_max, r);
          }
        }
        const double bound = std::asin(r_min / (2 * r_max)) * kDegPerRad;
        if (angle < bound) corners.push_back({ring[i], angle, bound});
      }
    }
  }
  return corners;
}

}  // namespace disktune

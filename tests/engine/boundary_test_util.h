// Brute-force references over every boundary edge of a polygon domain: the distance from a point
// to the boundary (where pinned boundary disks lie; engine and service tests alike) and the
// even-odd rule (what Domain::Contains must agree with away from the boundary).
#ifndef DISKTUNE_TESTS_ENGINE_BOUNDARY_TEST_UTIL_H_
#define DISKTUNE_TESTS_ENGINE_BOUNDARY_TEST_UTIL_H_

#include <algorithm>
#include <cmath>

#include "server/engine/domain/domain.h"
#include "server/engine/geometry/geometry.h"

namespace disktune {

inline double DistanceToBoundary(const Domain& domain, Point2 p) {
  double best = INFINITY;
  for (const Segment2& e : domain.boundary()) {
    const Vector2 ab = e.b - e.a;
    const double t = std::clamp(Dot(p - e.a, ab) / SquaredLength(ab), 0.0, 1.0);
    best = std::min(best, Distance(p, e.a + t * ab));
  }
  return best;
}

// Crossing-number parity over every edge.
inline bool BruteInside(const Domain& domain, Point2 p) {
  bool inside = false;
  for (const Segment2& s : domain.boundary()) {
    if ((s.a.y > p.y) != (s.b.y > p.y)) {
      const double x = s.a.x + (p.y - s.a.y) * (s.b.x - s.a.x) / (s.b.y - s.a.y);
      if (x > p.x) inside = !inside;
    }
  }
  return inside;
}

}  // namespace disktune

#endif  // DISKTUNE_TESTS_ENGINE_BOUNDARY_TEST_UTIL_H_

// The distance from a point to the boundary of a polygon domain, for tests that check where
// pinned boundary disks lie (engine and service tests alike).
#ifndef DISKTUNE_TESTS_ENGINE_BOUNDARY_TEST_UTIL_H_
#define DISKTUNE_TESTS_ENGINE_BOUNDARY_TEST_UTIL_H_

#include <algorithm>
#include <cmath>

#include "server/engine/domain.h"
#include "server/engine/geometry.h"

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

}  // namespace disktune

#endif  // DISKTUNE_TESTS_ENGINE_BOUNDARY_TEST_UTIL_H_

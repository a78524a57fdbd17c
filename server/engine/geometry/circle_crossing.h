// The crossings of two circles and of a circle with a segment: the corners of voids (the paper's
// "intersection corners") and the attractor points of crystal growth all come from here.
#ifndef DISKTUNE_SERVER_ENGINE_GEOMETRY_CIRCLE_CROSSING_H_
#define DISKTUNE_SERVER_ENGINE_GEOMETRY_CIRCLE_CROSSING_H_

#include <algorithm>
#include <cmath>

#include "server/engine/geometry/geometry.h"
#include "server/engine/geometry/tolerance.h"

namespace disktune {

// The crossings of the circles (c1, r1) and (c2, r2), written to out[0..n); returns n. Circles
// that touch within kEps (their centres (r1 + r2)(1 + kEps) apart or closer) give their touching
// point, so that a sliver the tolerance hides is not lost; concentric circles and a circle inside
// the other give none.
inline int CircleCrossings(Point2 c1, double r1, Point2 c2, double r2, Point2 out[2]) {
  const Vector2 d = c2 - c1;
  const double d2 = SquaredLength(d);
  if (d2 == 0) return 0;
  const double sum = (r1 + r2) * (1 + kEps);
  if (d2 > sum * sum) return 0;
  const double diff = std::abs(r1 - r2) * (1 - kEps);
  if (d2 < diff * diff) return 0;  // one circle inside the other
  const double dist = std::sqrt(d2);
  const double a = (d2 + r1 * r1 - r2 * r2) / (2 * dist);
  const double h2 = r1 * r1 - a * a;
  const Vector2 u = (1 / dist) * d;
  const Point2 m = c1 + a * u;
  if (h2 <= 0) {
    out[0] = m;
    return 1;
  }
  const double h = std::sqrt(h2);
  const Vector2 perp{-u.y, u.x};
  out[0] = m + h * perp;
  out[1] = m - h * perp;
  return 2;
}

// The equal-radius case, CircleCrossings(c, r, c + d, r) without the touching tolerance: the two
// points of the perpendicular bisector of c and c + d at distance r from both (one point twice
// when |d| = 2r). 0 when d = 0 or |d| > 2r. `d` may be a minimum-image vector on the torus.
inline int EqualCircleCrossings(Point2 c, Vector2 d, double r, Point2 out[2]) {
  const double d2 = SquaredLength(d);
  if (d2 == 0 || d2 > 4 * r * r) return 0;
  const double h = std::sqrt(std::max(r * r - d2 / 4, 0.0)) / std::sqrt(d2);
  const Point2 mid = c + 0.5 * d;
  const Vector2 perp{-d.y * h, d.x * h};
  out[0] = mid + perp;
  out[1] = mid - perp;
  return 2;
}

// The crossings of the circle (c, r) with the closed segment s; a segment touching the circle
// within kEps gives its touching point. Parameters within kRoundOff outside [0, 1] count as on
// the segment (round-off of a crossing at a vertex, which is a candidate corner of its own).
inline int SegmentCrossings(const Segment2& s, Point2 c, double r, Point2 out[2]) {
  const Vector2 dv = s.b - s.a;
  const double len2 = SquaredLength(dv);
  if (len2 == 0) return 0;
  const double t0 = Dot(c - s.a, dv) / len2;
  const Point2 q = s.a + t0 * dv;
  const double h2 = SquaredDistance(q, c);
  const double reach = r * (1 + kEps);
  if (h2 > reach * reach) return 0;
  const double half = std::sqrt(std::max(r * r - h2, 0.0) / len2);
  int n = 0;
  const double ts[2] = {t0 - half, t0 + half};
  for (int k = 0; k < (half > 0 ? 2 : 1); ++k) {
    double t = ts[k];
    if (t < -kRoundOff || t > 1 + kRoundOff) continue;
    t = std::clamp(t, 0.0, 1.0);
    out[n++] = s.a + t * dv;
  }
  return n;
}

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_GEOMETRY_CIRCLE_CROSSING_H_

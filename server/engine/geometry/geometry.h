// Plain value types for planar geometry. No CGAL here: the engine's public headers stay light,
// and the few translation units that triangulate convert to CGAL's Epick kernel themselves.
#ifndef DISKTUNE_SERVER_ENGINE_GEOMETRY_GEOMETRY_H_
#define DISKTUNE_SERVER_ENGINE_GEOMETRY_GEOMETRY_H_

#include <algorithm>
#include <cmath>
#include <vector>

#include "server/engine/geometry/tolerance.h"

namespace disktune {

// The scales the predicates handle: squared lengths from 1e-200 to 1e200 neither underflow nor
// overflow a double (a torus of side 1e-300 has an area of 0). Sides, coordinates and radii must
// lie within them.
inline constexpr double kMinLength = 1e-100;
inline constexpr double kMaxLength = 1e100;

struct Vector2 {
  double x = 0;
  double y = 0;
};

struct Point2 {
  double x = 0;
  double y = 0;
  friend bool operator==(const Point2&, const Point2&) = default;
};

inline Vector2 operator-(Point2 a, Point2 b) { return {a.x - b.x, a.y - b.y}; }
inline Point2 operator+(Point2 p, Vector2 v) { return {p.x + v.x, p.y + v.y}; }
inline Point2 operator-(Point2 p, Vector2 v) { return {p.x - v.x, p.y - v.y}; }
inline Vector2 operator+(Vector2 a, Vector2 b) { return {a.x + b.x, a.y + b.y}; }
inline Vector2 operator-(Vector2 a, Vector2 b) { return {a.x - b.x, a.y - b.y}; }
inline Vector2 operator*(double s, Vector2 v) { return {s * v.x, s * v.y}; }
inline double Dot(Vector2 a, Vector2 b) { return a.x * b.x + a.y * b.y; }
inline double Cross(Vector2 a, Vector2 b) { return a.x * b.y - a.y * b.x; }
inline double SquaredLength(Vector2 v) { return v.x * v.x + v.y * v.y; }
inline double Length(Vector2 v) { return std::sqrt(SquaredLength(v)); }
inline double SquaredDistance(Point2 a, Point2 b) { return SquaredLength(a - b); }
inline double Distance(Point2 a, Point2 b) { return Length(a - b); }

// Axis-aligned box [lo, hi] (closed).
struct Box2 {
  Point2 lo;
  Point2 hi;
  double width() const { return hi.x - lo.x; }
  double height() const { return hi.y - lo.y; }
  bool Contains(Point2 p) const { return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y; }
  bool Intersects(const Box2& o) const {
    return lo.x <= o.hi.x && o.lo.x <= hi.x && lo.y <= o.hi.y && o.lo.y <= hi.y;
  }
};

struct Segment2 {
  Point2 a;
  Point2 b;
};

inline double SquaredDistanceToSegment(Point2 p, const Segment2& s) {
  const Vector2 ab = s.b - s.a;
  const double len2 = SquaredLength(ab);
  double t = len2 > 0 ? Dot(p - s.a, ab) / len2 : 0;
  t = std::clamp(t, 0.0, 1.0);
  return SquaredDistance(p, s.a + t * ab);
}

// A closed ring of vertices; the closing edge from back() to front() is implied.
using Ring = std::vector<Point2>;

// Outer ring first, then holes (the WKT order).
struct Polygon {
  std::vector<Ring> rings;
};

using MultiPolygon = std::vector<Polygon>;

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_GEOMETRY_GEOMETRY_H_

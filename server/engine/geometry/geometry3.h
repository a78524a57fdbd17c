// Plain value types for 3D geometry, the surface domains' counterpart of geometry.h: points of a
// triangle mesh, the vectors between them and their boxes. No CGAL, as for the plane.
#ifndef DISKTUNE_SERVER_ENGINE_GEOMETRY_GEOMETRY3_H_
#define DISKTUNE_SERVER_ENGINE_GEOMETRY_GEOMETRY3_H_

#include <algorithm>
#include <cmath>

namespace disktune {

struct Vector3 {
  double x = 0;
  double y = 0;
  double z = 0;
};

struct Point3 {
  double x = 0;
  double y = 0;
  double z = 0;
  friend bool operator==(const Point3&, const Point3&) = default;
};

inline Vector3 operator-(Point3 a, Point3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Point3 operator+(Point3 p, Vector3 v) { return {p.x + v.x, p.y + v.y, p.z + v.z}; }
inline Vector3 operator+(Vector3 a, Vector3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vector3 operator-(Vector3 a, Vector3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vector3 operator*(double s, Vector3 v) { return {s * v.x, s * v.y, s * v.z}; }
inline double Dot(Vector3 a, Vector3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vector3 Cross(Vector3 a, Vector3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double SquaredLength(Vector3 v) { return Dot(v, v); }
inline double Length(Vector3 v) { return std::sqrt(SquaredLength(v)); }
inline double SquaredDistance(Point3 a, Point3 b) { return SquaredLength(a - b); }
inline double Distance(Point3 a, Point3 b) { return Length(a - b); }
// The point a + t (b - a).
inline Point3 Lerp(Point3 a, Point3 b, double t) { return a + t * (b - a); }
inline Point3 Midpoint(Point3 a, Point3 b) {
  return {0.5 * (a.x + b.x), 0.5 * (a.y + b.y), 0.5 * (a.z + b.z)};
}
// Area of the triangle abc.
inline double TriangleArea(Point3 a, Point3 b, Point3 c) {
  return 0.5 * Length(Cross(b - a, c - a));
}

// Axis-aligned box [lo, hi] (closed).
struct Box3 {
  Point3 lo;
  Point3 hi;
  void Extend(Point3 p) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  double Diagonal() const { return Distance(lo, hi); }
};

// A triangle with 3D corners.
struct Triangle3 {
  Point3 a;
  Point3 b;
  Point3 c;
  double Area() const { return TriangleArea(a, b, c); }
  Box3 Bounds() const {
    Box3 box{a, a};
    box.Extend(b);
    box.Extend(c);
    return box;
  }
};

// The squared distance from p to the segment [a, b] (a point when a == b).
inline double SquaredDistanceToSegment(Point3 p, Point3 a, Point3 b) {
  const Vector3 ab = b - a;
  const double len2 = SquaredLength(ab);
  const double t = len2 > 0 ? std::clamp(Dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
  return SquaredDistance(p, a + t * ab);
}

// The point of `t` closest to p (Ericson, Real-Time Collision Detection, 5.1.5): regions of the
// vertices, then of the edges, then the face.
Point3 ClosestPointOnTriangle(Point3 p, const Triangle3& t);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_GEOMETRY_GEOMETRY3_H_

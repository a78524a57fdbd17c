// When a mesh triangle is obtuse: one definition for the server's figures (mesh_quality.cc counts
// obtuse_count with it) and the client's pictures (client/render.cc fills these triangles red),
// so that a picture never disagrees with the count it is shown beside. Header-only and free of
// CGAL and Abseil, so the client compiles it without the rest of the engine.
#ifndef DISKTUNE_SERVER_ENGINE_GEOMETRY_OBTUSE_H_
#define DISKTUNE_SERVER_ENGINE_GEOMETRY_OBTUSE_H_

#include <algorithm>
#include <cmath>
#include <numbers>

#include "server/engine/geometry/geometry.h"
#include "server/engine/geometry/geometry3.h"

namespace disktune {

// An angle is obtuse above 90 degrees plus this: the paper's meshes reach 90.00 exactly (a square
// of disks cut by its diagonal), and round-off there must not count as obtuse.
inline constexpr double kObtuseSlackDeg = 1e-9;

// The angle of triangle (p, q, r) at p, in degrees in [0, 180]. atan2 of |cross| and dot stays
// accurate near 0 and 180 degrees, where acos of the normalised dot does not.
inline double CornerAngleDeg(Point2 p, Point2 q, Point2 r) {
  const Vector2 u = q - p, w = r - p;
  return std::atan2(std::fabs(Cross(u, w)), Dot(u, w)) * (180 / std::numbers::pi);
}

// The same in 3D (surface meshes); a name of its own, as brace-initialised points would make an
// overload ambiguous.
inline double CornerAngleDeg3D(Point3 p, Point3 q, Point3 r) {
  const Vector3 u = q - p, w = r - p;
  return std::atan2(Length(Cross(u, w)), Dot(u, w)) * (180 / std::numbers::pi);
}

// True when a triangle whose largest angle is `largest_angle_deg` is obtuse: that angle exceeds
// 90 degrees by more than kObtuseSlackDeg.
inline bool IsObtuseLargestAngle(double largest_angle_deg) {
  return largest_angle_deg > 90 + kObtuseSlackDeg;
}

inline bool IsObtuseTriangle(Point2 a, Point2 b, Point2 c) {
  return IsObtuseLargestAngle(
      std::max({CornerAngleDeg(a, b, c), CornerAngleDeg(b, c, a), CornerAngleDeg(c, a, b)}));
}

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_GEOMETRY_OBTUSE_H_

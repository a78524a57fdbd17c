// Polygon corners at which no valid packing has a non-obtuse mesh (issue 11's forced cases).
//
// Why a bound exists: a non-obtuse triangle holds its circumcentre c, at distance R from its
// vertices. In a maximal packing some disk p covers c, |p - c| <= r_p <= r_max; in a
// (constrained) Delaunay mesh no centre lies strictly inside the circumcircle where the triangle
// sees it, so unless a boundary hides p, R <= r_max. A conflict-free packing keeps every edge at
// least r_min, and an edge is 2 R sin of the angle facing it, so every angle is at least
// asin(r_min / (2 r_max)): 30 degrees for equal disks (the theta_min >= 30 of the paper's
// non-obtuse meshes). A pinned corner sharper than that is split among triangles whose angles
// there are sharper still: one of them is obtuse in every packing. We take r_min and r_max over
// the sizing near the corner, and certify only corners with no other boundary within
// kSharpCornerClearRadii r_max, where no disk behind a boundary can reach a triangle's
// circumcentre at the corner (a corner of a thin notch or near another tooth is left out).
#ifndef DISKTUNE_SERVER_ENGINE_NONOBTUSE_SHARP_CORNERS_H_
#define DISKTUNE_SERVER_ENGINE_NONOBTUSE_SHARP_CORNERS_H_

#include <vector>

#include "server/engine/domain/sizing_function.h"
#include "server/engine/geometry/geometry.h"
#include "server/engine/packing/packing.h"

namespace disktune {

inline constexpr double kSharpCornerClearRadii = 4;

struct SharpCorner {
  Point2 at;
  double angle_deg = 0;  // the domain's interior angle there
  double bound_deg = 0;  // the smallest angle a non-obtuse mesh can have there
};

// The angle swept counter-clockwise from `from` to `to`, in degrees in (0, 360] (360 for equal
// directions): the domain's angle at a boundary point from the edge leaving it to the edge
// arriving at it (orientation normalised, the domain on the left of every edge).
double CounterClockwiseAngleDeg(Vector2 from, Vector2 to);

// The domain's interior angle at ring vertex `i`, in degrees in (0, 360).
double InteriorAngleDeg(const Ring& ring, size_t i);

// Bounds of `sizing` over the square of half-width `reach` around p: its values on a grid of
// nodes, widened by the 1-Lipschitz bound between them (BindTo checks it) and kept within the
// sizing's own bounds; exact for uniform sizing.
void SizingRangeNear(const SizingFunction& sizing, Point2 p, double reach, double* r_min,
                     double* r_max);

// The corners of a boundary-conforming `packing`'s domain that carry a pinned disk and are sharper
// than asin(r_min (1 - kEps) / (2 r_max (1 + kEps))), r_min and r_max bounding the sizing within
// 2 r_max of the corner (on a grid, widened by the sizing's 1-Lipschitz bound between nodes), with
// no boundary edge but the corner's own within kSharpCornerClearRadii r_max. Empty on the torus.
std::vector<SharpCorner> CornersForcingObtuse(const Packing& packing);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_NONOBTUSE_SHARP_CORNERS_H_

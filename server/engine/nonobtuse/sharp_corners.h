// Polygon corners at which no valid packing has a non-obtuse mesh (issue 11's forced cases).
//
// Why a bound exists: a non-obtuse triangle holds its circumcentre c. In a maximal packing c is
// covered, and in a (constrained) Delaunay mesh no centre lies inside the circumcircle where it
// sees the triangle, so near a convex corner c is covered only by a vertex of the triangle: the
// circumradius R is at most the largest radius of its vertices, r_max. A conflict-free packing
// keeps every edge at least the smaller radius of its ends, r_min, and an edge is 2 R sin of the
// angle facing it, so every angle is at least asin(r_min / (2 r_max)): 30 degrees for equal disks
// (the theta_min >= 30 of the paper's non-obtuse meshes). A corner sharper than that is split
// among triangles whose angles there are sharper still: one of them is obtuse in every packing.
#ifndef DISKTUNE_SERVER_ENGINE_NONOBTUSE_SHARP_CORNERS_H_
#define DISKTUNE_SERVER_ENGINE_NONOBTUSE_SHARP_CORNERS_H_

#include <vector>

#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/geometry/geometry.h"

namespace disktune {

struct SharpCorner {
  Point2 at;
  double angle_deg = 0;  // the domain's interior angle there
  double bound_deg = 0;  // the smallest angle a non-obtuse mesh can have there
};

// The domain's interior angle at ring vertex `i` (orientation normalised: the domain on the
// left of every edge), in degrees in (0, 360).
double InteriorAngleDeg(const Ring& ring, size_t i);

// The corners of `domain` sharper than asin(r_min / (2 r_max)), with r_min and r_max the extreme
// radii of `sizing` within 2 max_radius of the corner (sampled on a grid, the corner's own radius
// included). Empty for the torus.
std::vector<SharpCorner> CornersForcingObtuse(const Domain& domain, const SizingFunction& sizing);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_NONOBTUSE_SHARP_CORNERS_H_

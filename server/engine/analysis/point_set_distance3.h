// Distances between two point sets in 3D, the surface domains' sibling of point_set_distance.h
// (Table 3 of the paper on curved surfaces: d_H and d_RMS of a tuned surface packing against its
// initial centres, as a percentage of the input mesh's bounding-box diagonal). Distances are
// Euclidean (chordal) in 3D. Nearest neighbours come from a PointGrid3 over the target set,
// searched in growing cubes: O(N) expected for well-spread sets such as two packings of one
// surface; a query far from every target point scans the whole set at worst, never more.
#ifndef DISKTUNE_SERVER_ENGINE_ANALYSIS_POINT_SET_DISTANCE3_H_
#define DISKTUNE_SERVER_ENGINE_ANALYSIS_POINT_SET_DISTANCE3_H_

#include <span>

#include "absl/status/statusor.h"
#include "server/engine/analysis/point_set_distance.h"
#include "server/engine/base/run_control.h"
#include "server/engine/geometry/geometry3.h"

namespace disktune {

// Distances between `a` and `b` (the same figures as ComputePointSetDistance, a_to_b with a =
// the state, b = the reference), with `diagonal` (finite, >= 0: the domain's bounding-box
// diagonal) as the unit of percent(). INVALID_ARGUMENT when a set is empty, a coordinate is not
// finite or the diagonal is negative or not finite; CANCELLED / DEADLINE_EXCEEDED from `control`.
absl::StatusOr<PointSetDistance> ComputePointSetDistance3(std::span<const Point3> a,
                                                          std::span<const Point3> b,
                                                          double diagonal,
                                                          const RunControl& control = {});

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_ANALYSIS_POINT_SET_DISTANCE3_H_

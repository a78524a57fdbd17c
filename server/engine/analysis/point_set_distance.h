// Distances between two point sets (Table 3 of the paper: d_H and d_RMS, the distance from a
// point set to the nearest point of a reference set, as a percentage of the bounding-box
// diagonal). Nearest neighbours come from a bucket grid, minimum image on the torus: O(N)
// expected for well-spread sets such as packings.
#ifndef DISKTUNE_SERVER_ENGINE_ANALYSIS_POINT_SET_DISTANCE_H_
#define DISKTUNE_SERVER_ENGINE_ANALYSIS_POINT_SET_DISTANCE_H_

#include <cstdint>
#include <span>

#include "absl/status/statusor.h"
#include "server/engine/base/run_control.h"
#include "server/engine/domain/domain.h"
#include "server/engine/geometry/geometry.h"

namespace disktune {

// From each point of a set to the nearest point of another.
struct DirectedDistance {
  double max = 0;  // the directed Hausdorff distance
  double rms = 0;  // sqrt(mean of the squared distances)
};

struct PointSetDistance {
  DirectedDistance a_to_b;  // Table 3's figures with a = the state, b = the reference
  DirectedDistance b_to_a;
  // max(a_to_b.max, b_to_a.max): the symmetric Hausdorff distance.
  double hausdorff = 0;
  // sqrt of the mean squared nearest distance over the points of both sets together.
  double rms = 0;
  // The domain's bounding-box diagonal (L sqrt(2) on a torus of side L), the unit of percent().
  double diagonal = 0;
  double percent(double distance) const { return diagonal > 0 ? 100 * distance / diagonal : 0; }
};

// Distances between `a` and `b`, points of `domain` (on the torus they are wrapped and distances
// are minimum-image). INVALID_ARGUMENT when a set is empty or a coordinate is not finite;
// CANCELLED / DEADLINE_EXCEEDED from `control`.
absl::StatusOr<PointSetDistance> ComputePointSetDistance(const Domain& domain,
                                                         std::span<const Point2> a,
                                                         std::span<const Point2> b,
                                                         const RunControl& control = {});

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_ANALYSIS_POINT_SET_DISTANCE_H_

#include "server/engine/analysis/reference_comparison.h"

#include <utility>

namespace disktune {

absl::StatusOr<ReferenceComparison> CompareWithInitial(const Domain& domain,
                                                       std::span<const Point2> centers,
                                                       std::span<const Point2> initial,
                                                       const RunControl& control) {
  ReferenceComparison out;
  out.initial_vertex_count = static_cast<int64_t>(initial.size());
  out.vertex_count = static_cast<int64_t>(centers.size());
  if (!initial.empty()) {
    out.vertex_count_change_percent =
        100.0 * static_cast<double>(out.vertex_count - out.initial_vertex_count) /
        static_cast<double>(out.initial_vertex_count);
  }
  if (!initial.empty() && !centers.empty()) {
    absl::StatusOr<PointSetDistance> distance =
        ComputePointSetDistance(domain, centers, initial, control);
    if (!distance.ok()) return distance.status();
    out.distance = *std::move(distance);
  }
  return out;
}

}  // namespace disktune

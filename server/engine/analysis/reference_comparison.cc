#include "server/engine/analysis/reference_comparison.h"

#include <utility>

#include "server/engine/analysis/point_set_distance3.h"

namespace disktune {

namespace {

// The counts and their change; the distance is the caller's.
ReferenceComparison CountsOf(size_t vertex_count, size_t initial_vertex_count) {
  ReferenceComparison out;
  out.initial_vertex_count = static_cast<int64_t>(initial_vertex_count);
  out.vertex_count = static_cast<int64_t>(vertex_count);
  if (initial_vertex_count > 0) {
    out.vertex_count_change_percent =
        100.0 * static_cast<double>(out.vertex_count - out.initial_vertex_count) /
        static_cast<double>(out.initial_vertex_count);
  }
  return out;
}

}  // namespace

absl::StatusOr<ReferenceComparison> CompareWithInitial(const Domain& domain,
                                                       std::span<const Point2> centers,
                                                       std::span<const Point2> initial,
                                                       const RunControl& control) {
  ReferenceComparison out = CountsOf(centers.size(), initial.size());
  if (!initial.empty() && !centers.empty()) {
    absl::StatusOr<PointSetDistance> distance =
        ComputePointSetDistance(domain, centers, initial, control);
    if (!distance.ok()) return distance.status();
    out.distance = *std::move(distance);
  }
  return out;
}

absl::StatusOr<ReferenceComparison> CompareSurfaceWithInitial(const SurfaceMesh& mesh,
                                                              std::span<const Point3> centres,
                                                              std::span<const Point3> initial,
                                                              const RunControl& control) {
  ReferenceComparison out = CountsOf(centres.size(), initial.size());
  if (!initial.empty() && !centres.empty()) {
    absl::StatusOr<PointSetDistance> distance =
        ComputePointSetDistance3(centres, initial, mesh.bounding_box().Diagonal(), control);
    if (!distance.ok()) return distance.status();
    out.distance = *std::move(distance);
  }
  return out;
}

}  // namespace disktune

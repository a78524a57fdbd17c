// A tuned state against the packing it started from (Table 3 of the paper: the vertex count's
// change, and d_H and d_RMS as a percentage of the bounding-box diagonal), on a planar domain or
// on a surface.
#ifndef DISKTUNE_SERVER_ENGINE_ANALYSIS_REFERENCE_COMPARISON_H_
#define DISKTUNE_SERVER_ENGINE_ANALYSIS_REFERENCE_COMPARISON_H_

#include <cstdint>
#include <optional>
#include <span>

#include "absl/status/statusor.h"
#include "server/engine/analysis/point_set_distance.h"
#include "server/engine/base/run_control.h"
#include "server/engine/domain/domain.h"
#include "server/engine/domain/surface_mesh.h"
#include "server/engine/geometry/geometry.h"
#include "server/engine/geometry/geometry3.h"

namespace disktune {

struct ReferenceComparison {
  int64_t initial_vertex_count = 0;
  int64_t vertex_count = 0;
  // 100 (N - N0) / N0; 0 when the initial state was empty.
  double vertex_count_change_percent = 0;
  // Between the two sets; absent when either is empty.
  std::optional<PointSetDistance> distance;
};

// Compares `centers` (the state) with `initial` (the reference), points of `domain`.
// CANCELLED / DEADLINE_EXCEEDED from `control`.
absl::StatusOr<ReferenceComparison> CompareWithInitial(const Domain& domain,
                                                       std::span<const Point2> centers,
                                                       std::span<const Point2> initial,
                                                       const RunControl& control = {});

// The same on a surface domain (issue 13): `centres` and `initial` are points of `mesh`, their
// distances 3D (chordal, ComputePointSetDistance3), in percent of the diagonal of the input
// mesh's bounding box.
absl::StatusOr<ReferenceComparison> CompareSurfaceWithInitial(const SurfaceMesh& mesh,
                                                              std::span<const Point3> centres,
                                                              std::span<const Point3> initial,
                                                              const RunControl& control = {});

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_ANALYSIS_REFERENCE_COMPARISON_H_

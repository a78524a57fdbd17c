// Verification of a surface packing (guide sections 4 and 10): conflicts by a neighbour search in
// a hashed 3D grid, coverage on the restricted Voronoi diagram. Each input triangle is clipped by
// the bisector planes between the centres near it: the restricted Voronoi cell of centre i in
// triangle T is a convex polygon, and the distance to p_i, convex, is largest at one of its
// vertices, so the largest gap of S is the largest distance from a cell vertex to its centre.
//
// Variable sizing (packing.radii filled; guide sections 2 and 4): conflicts are pairs closer than
// min(r_i, r_j)(1 - 1e-9) and min_distance_ratio is over min(r_i, r_j); coverage is checked on the
// restricted power diagram (each triangle clipped by the radical planes), where the power function
// |x - p_i|^2 - r_i^2, convex on a cell, is largest at the cell's vertices; max_gap_ratio is
// min_i |x - p_i| / r_i at those vertices (as the planar verifier reports it over its power-diagram
// candidates: exact where the power function peaks, so above 1 + eps iff S is not covered, while
// a ratio peak elsewhere may be a little higher); density is sum pi (r_i / 2)^2 / area(S).
#ifndef DISKTUNE_SERVER_ENGINE_PACKING_SURFACE_PACKING_VERIFIER_H_
#define DISKTUNE_SERVER_ENGINE_PACKING_SURFACE_PACKING_VERIFIER_H_

#include <cstdint>

#include "absl/status/statusor.h"
#include "server/engine/base/run_control.h"
#include "server/engine/domain/surface_mesh.h"
#include "server/engine/geometry/geometry3.h"
#include "server/engine/packing/packing_stats.h"
#include "server/engine/packing/surface_packing.h"

namespace disktune {

struct SurfacePackingStats {
  // disk_count, density (the planar measure N pi (r / 2)^2 / area(S)), conflict_free,
  // maximal, min_distance_ratio and max_gap_ratio as for the plane, with 3D distances between
  // points of S; its max_gap_point (planar) is left at 0, see below.
  PackingStats stats;
  // Where the largest gap is, and on which input triangle.
  Point3 max_gap_point;
  int64_t max_gap_triangle = -1;
};

// The figures of `packing` on `mesh`. max_gap_ratio is exact up to 2; a triangle farther than
// 2 r from every centre reports at least 2 (the verdict, not maximal, is exact either way).
// INVALID_ARGUMENT when the packing's centres and triangles differ in number or a triangle index
// is out of range; CANCELLED or DEADLINE_EXCEEDED when `control` stops it.
absl::StatusOr<SurfacePackingStats> VerifySurfacePacking(const SurfaceMesh& mesh,
                                                         const SurfacePacking& packing,
                                                         const RunControl& control = {});

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_PACKING_SURFACE_PACKING_VERIFIER_H_

// Unbiased maximal Poisson-disk sampling of a surface domain S (a triangle mesh), with 3D
// Euclidean distances between points of S. The planar sampler's flat quadtree becomes a flat
// list of active pieces, sub-triangles of the input triangles: darts are drawn uniformly over
// the union of the active pieces (a piece by its area, then a point uniform in it), which always
// contains the uncovered part of S, so each accepted centre is uniform over the uncovered part.
// After a budget of darts the pieces are split in four at their edge midpoints and the children
// inside a single ball of radius r (its three corners inside: a ball is convex) are dropped,
// until no piece is left.
#ifndef DISKTUNE_SERVER_ENGINE_SAMPLING_SURFACE_MPS_H_
#define DISKTUNE_SERVER_ENGINE_SAMPLING_SURFACE_MPS_H_

#include <cstdint>

#include "absl/status/statusor.h"
#include "server/engine/base/run_control.h"
#include "server/engine/domain/surface_mesh.h"
#include "server/engine/domain/surface_sizing.h"
#include "server/engine/packing/surface_packing.h"

namespace disktune {

struct SurfaceMpsOptions {
  // Darts per active piece at a level before the pieces are split.
  double darts_per_piece = 1.0;
  // Levels of splitting below the first pieces (edges <= r): the last has edges below
  // 2^-40 r, far below the tolerance kEps r, where the pieces left are dropped.
  int max_levels = 40;
};

// Most pieces the first level may have (edges <= r; about 80 bytes each): about 7 a disk on a
// mesh of triangles smaller than r, more on slivers.
inline constexpr double kMaxSurfaceMpsPieces = 16.0 * 1024 * 1024;

// About N pi r^2 / 4 = 0.547 area(S): the disk count of an MPS of S, for caps before sampling.
double EstimateSurfaceMpsDiskCount(const SurfaceMesh& mesh, double radius);
// The pieces of the first level: each input triangle split until its edges are at most r.
double EstimateSurfaceMpsPieces(const SurfaceMesh& mesh, double radius);

// A maximal, conflict-free packing of S with radius r: no two centres closer than r, every point
// of S within r of a centre. Deterministic for (mesh, radius, seed). INVALID_ARGUMENT for a
// radius not finite or outside [kMinLength, kMaxLength]; RESOURCE_EXHAUSTED when the first level
// would exceed kMaxSurfaceMpsPieces (checked before any work); CANCELLED or DEADLINE_EXCEEDED
// when `control` stops it.
absl::StatusOr<SurfacePacking> SampleSurfaceMaximalPoissonDisks(
    const SurfaceMesh& mesh, double radius, uint64_t seed, const RunControl& control = {},
    const SurfaceMpsOptions& options = {});

// Variable sizing (per-vertex radii): the same sampler with disks of radius r(x) (guide section
// 2): a dart x is kept when |x - p_j| >= r_j for every centre j, and gets radius
// sizing.RadiusAt(its triangle, x); every point of S ends within r_i of some centre i. The first
// pieces have edges at most their smallest corner radius; a piece is dropped when one disk holds
// its three corners. The packing's radii hold r_i, its radius their smallest. Deterministic for
// (sizing, seed); RESOURCE_EXHAUSTED, CANCELLED and DEADLINE_EXCEEDED as above (the sizing was
// validated by SurfaceSizing::Create).
absl::StatusOr<SurfacePacking> SampleSurfaceMaximalPoissonDisks(
    const SurfaceSizing& sizing, uint64_t seed, const RunControl& control = {},
    const SurfaceMpsOptions& options = {});
// The estimates above for a variable sizing (the disk count from the mean of 1 / r^2 at each
// triangle's corners).
double EstimateSurfaceMpsDiskCount(const SurfaceSizing& sizing);
double EstimateSurfaceMpsPieces(const SurfaceSizing& sizing);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_SAMPLING_SURFACE_MPS_H_

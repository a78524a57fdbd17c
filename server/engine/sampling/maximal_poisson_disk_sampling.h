// Unbiased maximal Poisson-disk sampling (MPS) with a flat quadtree of active cells
// (Ebeida et al. 2011, 2012): darts are thrown uniformly into the union of the active cells,
// which always contains the uncovered part of D, and cells are split and pruned as they fill.
#ifndef DISKTUNE_SERVER_ENGINE_SAMPLING_MAXIMAL_POISSON_DISK_SAMPLING_H_
#define DISKTUNE_SERVER_ENGINE_SAMPLING_MAXIMAL_POISSON_DISK_SAMPLING_H_

#include <cstdint>
#include <span>

#include "absl/status/statusor.h"
#include "server/engine/base/run_control.h"
#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/geometry/geometry.h"
#include "server/engine/packing/packing.h"

namespace disktune {

struct MpsOptions {
  // Misses allowed per active cell at a level before the cells are split.
  double miss_budget_per_cell = 0.8;
  // Deepest level of 32-bit cell coordinates (the sampler lowers it to what the grid allows, then
  // goes on with 64-bit ones). A test hook: the packing does not depend on it. The levels go on
  // until no active cell is left; the last, 30 levels below the base grid, has cells of diagonal
  // below kEps r_min.
  int max_narrow_level = 30;
  // Threads for the darts' first pass and the refinement; 0: one per hardware thread. The
  // packing does not depend on it.
  int threads = 0;
};

// An estimate of the disk count of an MPS of D, cheap enough to check a cap before sampling.
double EstimateMpsDiskCount(const Domain& domain, const SizingFunction& bound_sizing);

// The cells of the sampler's base grid (side r_min / sqrt(2) over the bounding box). The
// sampler's time and memory follow this, not the disk count: a variable sizing with a tiny r_min
// makes few disks but a huge grid, so servers should cap it too.
double EstimateMpsGridCells(const Domain& domain, const SizingFunction& bound_sizing);

// The sampler's boundary work on a polygon, in edge visits: the pairs (base cell, boundary edge)
// that meet, about the sum over edges of 1 + (|dx| + |dy|) / s with s = r_min / sqrt(2). Every
// boundary test of a cell visits the edges near it, so on a jagged boundary (teeth taller than
// r_min) the time follows this, not the disk count or the vertex count: servers should cap it
// too. Linear in the vertex count; 0 on the torus.
double EstimateMpsBoundaryWork(const Domain& domain, const SizingFunction& bound_sizing);

// Samples a maximal, conflict-free packing of D. Deterministic for (domain, sizing, seed).
// `bound_sizing` must be bound to `domain`. Returns CANCELLED or DEADLINE_EXCEEDED when `control`
// stops it, RESOURCE_EXHAUSTED when the background grid would be too large.
absl::StatusOr<Packing> SampleMaximalPoissonDisks(const Domain& domain,
                                                  const SizingFunction& bound_sizing, uint64_t seed,
                                                  const RunControl& control = {},
                                                  const MpsOptions& options = {});

// As above, around `pinned` disks placed first (the boundary disks of SampleBoundary): they come
// out as pinned disks of the packing, at exactly these positions, and the rest of D is sampled
// unbiased around them until maximal. They must lie in D and be conflict-free
// (|p_i - p_j| >= min(r_i, r_j)); INVALID_ARGUMENT says which are not. The sampler's grid stores
// them to 2^-32 of a cell (about 1e-10 r), well within the tolerance kEps of its predicates.
absl::StatusOr<Packing> SampleMaximalPoissonDisks(const Domain& domain,
                                                  const SizingFunction& bound_sizing,
                                                  std::span<const Point2> pinned, uint64_t seed,
                                                  const RunControl& control = {},
                                                  const MpsOptions& options = {});

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_SAMPLING_MAXIMAL_POISSON_DISK_SAMPLING_H_

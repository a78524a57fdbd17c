// Pinned boundary disks for boundary-conforming packings of polygon domains (issue 4): every
// polygon vertex, then an unbiased 1D maximal Poisson-disk sampling of the edges, all
// conflict-free in 2D. The Delaunay mesh of a packing built around them has the boundary
// sub-segments between consecutive pinned points as edges, as the paper's 2D meshes do.
#ifndef DISKTUNE_SERVER_ENGINE_SAMPLING_BOUNDARY_SAMPLING_H_
#define DISKTUNE_SERVER_ENGINE_SAMPLING_BOUNDARY_SAMPLING_H_

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "server/engine/base/run_control.h"
#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/geometry/geometry.h"
#include "server/engine/packing/packing.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"

namespace disktune {

struct BoundarySampling {
  // The pinned centres: the polygon vertices first (polygon, ring and vertex order), then the edge
  // samples in the order they were drawn. Radii are r(centre).
  std::vector<Point2> centers;
  // How many of `centers` are polygon vertices.
  int64_t vertex_count = 0;
  // Vertices left out because they lie inside the disk of an earlier vertex (|v - p| < r(p)):
  // two vertices closer than their radii cannot both be pinned, so the first in order is kept and
  // the later one, being covered, is not. The boundary near such a vertex is then followed by the
  // chord between the pinned points around it.
  int64_t skipped_vertex_count = 0;
};

struct BoundarySamplingOptions {
  // 0: the plain maximal sampling, whose sub-segments (between consecutive pinned points) reach
  // 2 r. Otherwise, in (1, 2): the edges whose sub-segments are longer than this many radii get
  // their edge samples drawn again, so that every sub-segment along them is between 1 and this
  // many radii (the lengths random, their count as before where it allows). For non-obtuse
  // meshes: beside a sub-segment near 2 r long, the disk that covers the boundary's middle must
  // come so close to it that its angle is obtuse; sqrt(2) leaves room. Only edges between two
  // pinned polygon vertices, and only where the new samples conflict with no other pinned disk;
  // the rest is left as drawn (an edge shorter than this many radii, for one, is one sub-segment).
  double max_subsegment_radii = 0;
};
// The bounds of max_subsegment_radii (besides 0): above 1 by a margin that leaves the drawn
// lengths room (see kGapMargin), and at most 2, the plain sampling's own bound.
inline constexpr double kMinMaxSubsegmentRadii = 1.02;
inline constexpr double kMaxMaxSubsegmentRadii = 2.0;

// An upper bound on SampleBoundary's disk count, cheap enough to check a cap first: consecutive
// pinned points along an edge are at least r_min apart, so at most perimeter / r_min + vertices.
double EstimateBoundaryDiskCount(const Domain& domain, const SizingFunction& bound_sizing);

// SampleBoundary's work, in the units of EstimateMpsBoundaryWork (add the two for a
// boundary-conforming packing): the edge pieces it samples (of r_min / 2, at least one an edge),
// each weighted by what a piece costs (built with its interval list, bucketed, kept in the length
// tree, cut by the pinned disks that reach it): about 10 of the sampler's edge visits, measured on
// sawtooth boundaries (2026-12, 2-core machine, loaded: 1.0 10^6 pieces 1.2 s and 2.4 10^6 pieces
// 8 s, against 0.1 to 0.2 us a sampler visit). 0 on the torus.
double EstimateBoundarySamplingWork(const Domain& domain, const SizingFunction& bound_sizing);

// Samples the pinned boundary disks of a polygon domain. Vertices first, in order, each kept
// unless it lies inside an earlier vertex's disk. Then edge points are drawn uniformly from the
// part of the whole boundary (every ring, holes too) that no pinned disk covers yet, one at a
// time, until none is left: the 1D analogue of MPS, unbiased over the boundary length. A point is
// uncovered when |x - p_j| >= r_j for every pinned j (2D distance, so sharp corners and nearby
// holes are handled: a point covered from another edge is never drawn). Results: no two pinned
// disks conflict (|p_i - p_j| >= min(r_i, r_j)) and every boundary point lies in a pinned disk.
// Deterministic for (domain, sizing, seed). `bound_sizing` must be bound to `domain`.
// With options.max_subsegment_radii, the edges with a longer sub-segment are then sampled again
// as that option says (the result no longer unbiased there, still conflict-free and covering).
// Errors: INVALID_ARGUMENT on the torus or for max_subsegment_radii not 0 nor in (1, 2),
// FAILED_PRECONDITION for an unbound sizing, RESOURCE_EXHAUSTED when the boundary is too long for
// the smallest radius.
absl::StatusOr<BoundarySampling> SampleBoundary(const Domain& domain,
                                                const SizingFunction& bound_sizing, uint64_t seed,
                                                const BoundarySamplingOptions& options = {});

// A boundary-conforming packing of a polygon domain: SampleBoundary's disks as pinned disks, then
// an unbiased MPS of the rest of D around them (SampleMaximalPoissonDisks with pinned disks).
// Conflict-free and maximal as any MPS. Errors as the two calls.
absl::StatusOr<Packing> SampleBoundaryConformingPacking(
    const Domain& domain, const SizingFunction& bound_sizing, uint64_t seed,
    const RunControl& control = {}, const MpsOptions& options = {},
    const BoundarySamplingOptions& boundary_options = {});

// The boundary sub-segments between consecutive pinned points along every ring of D, in ring
// order: the edges a boundary-conforming mesh must have. A pinned point belongs to an edge when it
// lies within 1e-11 of the bounding box's size from it. Rings with fewer than two pinned points
// give no segment; a ring with exactly two gives one.
std::vector<Segment2> BoundarySubsegments(const Domain& domain, std::span<const Point2> pinned);
// The same sub-segments as pairs of indices into `pinned`.
std::vector<std::pair<int32_t, int32_t>> BoundarySubsegmentIndices(const Domain& domain,
                                                                   std::span<const Point2> pinned);
// The sub-segments between the pinned disks of a boundary-conforming packing, as pairs of disk
// indices.
std::vector<std::pair<int32_t, int32_t>> BoundarySubsegmentDisks(const Packing& packing);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_SAMPLING_BOUNDARY_SAMPLING_H_

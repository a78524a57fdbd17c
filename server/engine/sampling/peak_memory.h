// Peak memory of the engine's long operations, estimated before they run, so that a server can
// refuse work that would not fit its memory instead of being killed half-way through it. Each
// estimate models what the operation allocates (the sampler's grid and active cells, the
// verifier's and the mesh's CGAL triangulations, the periodogram, the tuner's tile copies) with
// per-disk coefficients measured as the growth of the process's peak RSS (VmHWM) on uniform,
// variable and polygon packings of 10^5 to 5 x 10^6 disks, and a margin on top
// (tests/service/peak_memory_test.cc measures them again). Estimates are in bytes, as doubles:
// they may exceed any integer type for absurd requests, which the caller then refuses.
#ifndef DISKTUNE_SERVER_ENGINE_SAMPLING_PEAK_MEMORY_H_
#define DISKTUNE_SERVER_ENGINE_SAMPLING_PEAK_MEMORY_H_

#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/packing/packing.h"

namespace disktune {

// What a Packing of about `disk_count` disks on (domain, bound_sizing) holds: Packing::MemoryBytes
// (centres, radii, pinned flags, the background grid) and its copies of the domain and sizing.
double EstimatePackingBytes(const Domain& domain, const SizingFunction& bound_sizing,
                            double disk_count, bool pinned);

// The same for an existing packing (its copy, as a snapshot for a reader, costs this).
double PackingBytes(const Packing& packing);

// A create: SampleMaximalPoissonDisks (or SampleBoundaryConformingPacking) then VerifyPacking,
// the resulting packing and a session's copy of its initial centres (16 bytes a disk) included.
// The sampler's grid follows EstimateMpsGridCells, the rest EstimateMpsDiskCount (and
// EstimateBoundaryDiskCount when boundary-conforming).
double EstimateCreatePeakBytes(const Domain& domain, const SizingFunction& bound_sizing,
                               bool boundary_conforming);

// VerifyPacking of a packing of `disk_count` disks: its site copies and triangulation (Delaunay
// for a uniform radius, regular for a variable one), beyond the packing.
double EstimateVerifyPeakBytes(double disk_count, bool uniform_sizing);

// A mesh of `packing` as a reader builds it: a snapshot copy, DelaunayMesh (sites,
// triangulation, the TriangleMesh), ComputeMeshQuality and ComputePointSetDistance against the
// initial centres, and the mesh kept while it is streamed.
double EstimateMeshPeakBytes(const Packing& packing);

// An analysis of `packing`: a snapshot copy, BondOrientationalOrder, ComputeRadialDistribution
// and, when max_frequency > 0, ComputePeriodogram at it (8 (2m + 1)^2 bytes) with a float image
// of it and that image serialized (when `with_image`).
double EstimateAnalysisPeakBytes(const Packing& packing, int max_frequency, bool with_image);

// A Tune of `packing` towards `target_density`: DensityTuner's buffers and tile copies, the
// packing's growth to the target (its vectors may double their capacity on the way) and the
// final VerifyPacking.
double EstimateTunePeakBytes(const Packing& packing, double target_density);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_SAMPLING_PEAK_MEMORY_H_

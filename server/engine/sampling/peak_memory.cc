#include "server/engine/sampling/peak_memory.h"

#include <algorithm>
#include <cmath>

#include "server/engine/sampling/boundary_sampling.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"

namespace disktune {
namespace {

// The coefficients below are measured peaks (VmHWM growth over a trimmed heap, through the
// service) per unit, rounded up; each estimate is their sum times kMargin. The measurements are
// tests/service/peak_memory_test.cc's (DISKTUNE_PEAK_DISKS=1e6 and 5e6) and in the README.
constexpr double kMargin = 1.25;
// Allocations of a few hundred kB that every operation makes whatever its size (blocks of
// darts, thread stacks, CGAL's allocator pools) and that a per-disk figure misses at small sizes.
constexpr double kFixedBytes = 4 << 20;

// Packing (packing.h): centres (16 bytes), the grid's next links (4), radii when the sizing
// varies (8), pinned flags (1); one 4-byte head per background-grid cell of side r_max, at most
// 64 Mi cells (packing.cc).
constexpr double kCenterBytes = 16 + 4;
constexpr double kRadiusBytes = 8;
constexpr double kGridHeadBytes = 4;
constexpr double kMaxGridHeads = 64.0 * 1024 * 1024;
// A domain's copy: its polygons' vertices (16 bytes) and boundary segments (32), per edge.
constexpr double kDomainBytesPerEdge = 48;

// The sampler (maximal_poisson_disk_sampling.cc): per base-grid cell a centre code (8 bytes), a
// radius when the sizing varies (8), a fresh bit, and the active cells (8 bytes each), which a
// refinement holds twice over with their children.
constexpr double kSamplerBytesPerCell = 8 + 0.125 + 3 * 8;
constexpr double kSamplerRadiusBytesPerCell = 8;

// VerifyPacking's sites and triangulation per disk (the torus adds a ghost band of about n / 8):
// Delaunay for a uniform radius, regular (weighted points, hidden vertices) otherwise. A whole
// create measured 195 to 201 bytes a disk uniform (10^6 and 5 x 10^6, torus and polygons) and
// 281 to 287 radial, packing and initial centres (42 and 50) included.
constexpr double kVerifyBytesPerDisk = 160;
constexpr double kVerifyRegularBytesPerDisk = 245;

// DelaunayMesh's sites and triangulation per disk, then what stays: the TriangleMesh (vertices,
// 2 N triangles with their periodic offsets) and ComputeMeshQuality's or
// ComputePointSetDistance's work, whichever is larger. A whole GetMesh measured 242 to 251 bytes
// a disk at 10^6 and 287 at 5 x 10^6 (uniform torus), the snapshot included.
constexpr double kMeshBuildBytesPerDisk = 210;
constexpr double kMeshKeptBytesPerDisk = 16 + 2 * (12 + 6);
constexpr double kMeshFiguresBytesPerDisk = 100;

// Analysis: BondOrientationalOrder's and ComputeRadialDistribution's work per disk.
constexpr double kAnalysisBytesPerDisk = 16;

// Tuning: the phases' void and corner buffers per disk, and per tile-group worker thread a copy
// of its tiles' neighbourhoods and a background grid of the whole domain (tiled_phase_runner.h).
// Small beside the final verification: a whole Tune from MPS to 0.7 measured 184 to 223 bytes a
// disk (uniform) and 277 to 286 (radial, to 0.6), the growth of the packing included.
constexpr double kTuneBytesPerDisk = 16;

double Squared(double x) { return x * x; }

double GridHeads(const Domain& domain, double r_max) {
  const Box2& box = domain.bounding_box();
  return std::min(box.width() * box.height() / Squared(r_max) + 1, kMaxGridHeads);
}

double DomainAndSizingBytes(const Domain& domain, const SizingFunction& sizing) {
  return kDomainBytesPerEdge * static_cast<double>(domain.boundary().size()) +
         static_cast<double>(sizing.MemoryBytes());
}

}  // namespace

double EstimatePackingBytes(const Domain& domain, const SizingFunction& bound_sizing,
                            double disk_count, bool pinned) {
  const double per_disk =
      kCenterBytes + (bound_sizing.uniform() ? 0 : kRadiusBytes) + (pinned ? 1 : 0);
  return per_disk * disk_count + kGridHeadBytes * GridHeads(domain, bound_sizing.max_radius()) +
         DomainAndSizingBytes(domain, bound_sizing);
}

double PackingBytes(const Packing& packing) {
  return static_cast<double>(packing.MemoryBytes()) +
         DomainAndSizingBytes(packing.domain(), packing.sizing());
}

double EstimateCreatePeakBytes(const Domain& domain, const SizingFunction& bound_sizing,
                               bool boundary_conforming) {
  const bool pinned = boundary_conforming && !domain.periodic();
  const double disks = EstimateMpsDiskCount(domain, bound_sizing) +
                       (pinned ? EstimateBoundaryDiskCount(domain, bound_sizing) : 0.0);
  const double cells = EstimateMpsGridCells(domain, bound_sizing);
  const double sampler =
      cells * (kSamplerBytesPerCell + (bound_sizing.uniform() ? 0 : kSamplerRadiusBytesPerCell));
  const double packing = EstimatePackingBytes(domain, bound_sizing, disks, pinned);
  const double verify = EstimateVerifyPeakBytes(disks, bound_sizing.uniform());
  // The sampler is freed before the verifier starts; the initial centres are copied after both.
  return kMargin * (packing + std::max(sampler, verify) + 16 * disks) + kFixedBytes;
}

double EstimateVerifyPeakBytes(double disk_count, bool uniform_sizing) {
  return (uniform_sizing ? kVerifyBytesPerDisk : kVerifyRegularBytesPerDisk) * disk_count;
}

double EstimateMeshPeakBytes(const Packing& packing) {
  const auto n = static_cast<double>(packing.size());
  const double work = std::max(kMeshBuildBytesPerDisk, kMeshFiguresBytesPerDisk) * n;
  return kMargin * (PackingBytes(packing) + kMeshKeptBytesPerDisk * n + work) + kFixedBytes;
}

double EstimateAnalysisPeakBytes(const Packing& packing, int max_frequency, bool with_image) {
  const auto n = static_cast<double>(packing.size());
  const double side = 2.0 * std::max(max_frequency, 0) + 1;
  const double periodogram = max_frequency > 0 ? 8 * Squared(side) : 0;
  // The image: floats in the response, then serialized once more by gRPC.
  const double image = max_frequency > 0 && with_image ? 2 * 4 * Squared(side) : 0;
  return kMargin * (PackingBytes(packing) + kAnalysisBytesPerDisk * n + periodogram + image) +
         kFixedBytes;
}

double EstimateTunePeakBytes(const Packing& packing, double target_density) {
  const auto n = static_cast<double>(packing.size());
  const double density = packing.density();
  // Injection adds disks towards the target (ejection only removes them); the final count is
  // about n target / density.
  const double final_n = density > 0 && target_density > density ? n * target_density / density : n;
  const double per_disk = static_cast<double>(packing.MemoryBytes()) / std::max(n, 1.0);
  // Vectors grow by doubling: up to twice the final disks' bytes while the old buffer is copied.
  const double growth = final_n > n ? per_disk * (2 * final_n - n) : 0;
  return kMargin * (growth + kTuneBytesPerDisk * final_n +
                    EstimateVerifyPeakBytes(final_n, packing.sizing().uniform())) +
         kFixedBytes;
}

}  // namespace disktune

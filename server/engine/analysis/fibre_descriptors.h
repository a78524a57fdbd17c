// Descriptors of a fibre arrangement on the torus, those materials scientists compare RVEs by
// (Pyrz; Melro et al.; Swaminathan, Ghosh and Pagano): the 1st to 3rd nearest-neighbour distance
// distributions, Ripley's K and L(r) - r, the nearest neighbour's orientation, the coefficient of
// variation of the Voronoi cell areas and the spread of the local fibre volume fraction over
// square windows of a few fibre diameters. Every distance is periodic (minimum image), so no edge
// correction is needed; fibres are the disks of radius R at the packing's centres.
#ifndef DISKTUNE_SERVER_ENGINE_ANALYSIS_FIBRE_DESCRIPTORS_H_
#define DISKTUNE_SERVER_ENGINE_ANALYSIS_FIBRE_DESCRIPTORS_H_

#include <array>
#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "server/engine/base/run_control.h"
#include "server/engine/mesh/mesh_quality.h"
#include "server/engine/packing/packing.h"

namespace disktune {

struct FibreDescriptorOptions {
  // The fibres' radius R (> 0, finite): a fibre session's fibre radius, else r / 2.
  double fibre_radius = 0;
  // Histogram bins of the nearest-neighbour distances over [0, 6 R) (three fibre diameters;
  // farther ones count in the last bin).
  int distance_bins = 60;
  // Ripley's K at `ripley_steps` distances up to `ripley_max_distance` (0: 10 R, five fibre
  // diameters, or half the side when that is shorter).
  int ripley_steps = 100;
  double ripley_max_distance = 0;
  // Histogram bins of the nearest neighbour's direction over [0, 180) degrees.
  int orientation_bins = 18;
  // Histogram bins of the Voronoi cell areas over the mean, over [0, 2).
  int voronoi_bins = 40;
  // Window sides of the local volume fraction, in fibre diameters; a side is rounded to divide
  // the torus into n x n equal windows, and sides that give fewer than 2 x 2 are left out.
  std::vector<double> window_diameters = {2, 3, 4, 6, 8};
};

// The distances from every fibre to its k-th nearest neighbour.
struct NeighbourDistances {
  int k = 0;
  double mean = 0;
  double sd = 0;
  double min = 0;
  double max = 0;
  Histogram histogram;  // in the domain's units
};

// The fibre volume fraction of each of n x n equal square windows tiling the torus.
struct LocalVolumeFraction {
  double window_diameters = 0;  // the side asked for, in fibre diameters
  double window_side = 0;       // the side used, side / n
  int64_t window_count = 0;     // n^2
  double mean = 0;              // the global Vf (the windows tile the torus)
  double sd = 0;
  double min = 0;
  double max = 0;
};

struct FibreDescriptors {
  int64_t fibre_count = 0;
  double fibre_radius = 0;
  double volume_fraction = 0;  // N pi R^2 / A
  std::array<NeighbourDistances, 3> nearest;
  // K(t) = A / (N (N - 1)) * #{ordered pairs closer than t}; pi t^2 for uncorrelated points.
  // L(t) = sqrt(K / pi); L - t is 0 for uncorrelated points, below 0 where fibres repel.
  std::vector<double> ripley_distance;
  std::vector<double> ripley_k;
  std::vector<double> ripley_l_minus_r;
  // The direction of the vector to the nearest neighbour, in degrees over [0, 180).
  Histogram orientation;
  // |mean of exp(2 i theta)| over the nearest-neighbour directions: 0 when isotropic, 1 when all
  // point one way.
  double orientation_order = 0;
  // Pearson's chi-square of the orientation histogram against the uniform one (its expectation
  // is the bin count less one for isotropic directions).
  double orientation_chi_square = 0;
  // The Voronoi cells (of the centres, periodic): their mean area is A / N.
  double voronoi_mean_area = 0;
  double voronoi_area_cv = 0;     // standard deviation / mean
  double voronoi_area_total = 0;  // the cells' sum: A up to rounding (a check)
  Histogram voronoi_area;         // cell area / mean area, over [0, 2)
  std::vector<LocalVolumeFraction> local_volume_fraction;
};

// The descriptors of `packing`'s centres as fibres of radius options.fibre_radius.
// FAILED_PRECONDITION on a polygon domain (periodic distances need the torus), with fewer than 4
// disks, or when a torus is too small for three neighbours within half its side;
// INVALID_ARGUMENT for options out of range; StopStatus() of `control` when told to stop.
absl::StatusOr<FibreDescriptors> ComputeFibreDescriptors(const Packing& packing,
                                                         const FibreDescriptorOptions& options,
                                                         const RunControl& control = RunControl());

// The area of the disk of radius r centred at c inside the box [x0, x1] x [y0, y1], exact up to
// rounding.
double DiskBoxIntersectionArea(Point2 c, double r, const Box2& box);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_ANALYSIS_FIBRE_DESCRIPTORS_H_

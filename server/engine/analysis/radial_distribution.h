// The radial distribution function g(r) of a packing's centres: the density of centres at
// distance r from a centre, relative to an ideal gas (uniform random points) of the same
// density, so g = 1 without correlation, g = 0 inside the conflict distance and peaks at the
// lattice distances of a crystal. Distances are normalised by the hexagonal spacing
// d_hex = sqrt(2 A / (sqrt(3) N)), the side of the triangular lattice of N points over area A,
// as Schlomer and Heck's PSA does.
#ifndef DISKTUNE_SERVER_ENGINE_ANALYSIS_RADIAL_DISTRIBUTION_H_
#define DISKTUNE_SERVER_ENGINE_ANALYSIS_RADIAL_DISTRIBUTION_H_

#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "server/engine/base/run_control.h"
#include "server/engine/packing/packing.h"

namespace disktune {

struct RadialDistributionOptions {
  int bins = 100;             // in [1, 100000]
  double max_distance = 4.0;  // in units of d_hex; finite, > 0
  // Torus: lower max_distance to side / 2 when it does not fit, instead of failing.
  bool shrink_to_fit = false;
};

struct RadialDistribution {
  double hex_spacing = 0;  // d_hex in the domain's units
  // Bin k covers [k, k + 1) * max_distance / bins (in units of d_hex); distance is its middle.
  std::vector<double> distance;
  std::vector<double> value;  // g
  // The centres whose neighbours were counted: all N on the torus, the inner ones in a polygon.
  int64_t reference_count = 0;
};

// INVALID_ARGUMENT, saying which, for bins or max_distance out of range.
absl::Status CheckRadialDistributionOptions(const RadialDistributionOptions& options);

// sqrt(2 area / (sqrt(3) n)).
double HexagonalSpacing(double area, int64_t n);

// g(r_k) = C_k / (N_ref (N - 1) / A * pi (r_k+^2 - r_k-^2)), C_k the ordered pairs (i, j),
// i a reference centre, whose distance lies in bin k, found through the packing's neighbour grid.
// An ideal gas of N points gives 1 in expectation.
// - Torus: every centre is a reference, distances are minimum-image; max_distance * d_hex must
//   not exceed side / 2 (so each annulus lies whole in one period): FAILED_PRECONDITION
//   otherwise, naming the largest max_distance that fits (or, with shrink_to_fit, that one).
// - Polygon: the reduced-sample (border) estimator: only centres whose square of half-side
//   max_distance * d_hex lies inside D are references, so every annulus counted lies in D and no
//   edge correction is needed; FAILED_PRECONDITION when no centre qualifies (lower
//   max_distance). The variance grows as the inner part of D shrinks.
// Needs N >= 2. INVALID_ARGUMENT for options out of range; StopStatus() of `control` when told
// to stop (polled every few hundred centres).
absl::StatusOr<RadialDistribution> ComputeRadialDistribution(
    const Packing& packing, const RadialDistributionOptions& options = {},
    const RunControl& control = RunControl());

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_ANALYSIS_RADIAL_DISTRIBUTION_H_

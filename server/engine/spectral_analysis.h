// Randomness figures of a packing (paper section 4, Figure 8): the periodogram of the centres on
// the torus with its radial average and anisotropy (the conventions of Schlomer and Heck's PSA),
// and the bond-orientational order |psi6| that rises as a packing turns into a lattice.
#ifndef DISKTUNE_SERVER_ENGINE_SPECTRAL_ANALYSIS_H_
#define DISKTUNE_SERVER_ENGINE_SPECTRAL_ANALYSIS_H_

#include <vector>

#include "absl/status/statusor.h"
#include "server/engine/packing.h"

namespace disktune {

struct OrientationalOrder {
  double global_psi6 = 0;      // |mean over disks of psi6_j|: 1 for a perfect lattice
  double mean_local_psi6 = 0;  // mean over disks of |psi6_j|
};

// psi6_j = (1/6) sum over the 6 nearest neighbours k of exp(6 i theta_jk). Needs >= 7 disks.
absl::StatusOr<OrientationalOrder> BondOrientationalOrder(const Packing& packing);

struct RadialSpectrum {
  // Annulus k holds the integer frequencies f != 0 with k - 1/2 <= |f| < k + 1/2 (in units of
  // 1/side); its frequency is reported normalised as k / sqrt(N), as PSA does.
  std::vector<double> frequency;
  std::vector<double> power;          // mean of P(f) = |sum exp(-2 pi i f.x / side)|^2 / N
  std::vector<double> anisotropy_db;  // 10 log10(variance / mean^2) over the annulus
};

// The periodogram at every integer frequency with |f| <= max_frequency (torus only:
// FAILED_PRECONDITION otherwise), radially averaged. Cost O(N max_frequency^2).
absl::StatusOr<RadialSpectrum> RadialPeriodogram(const Packing& packing, int max_frequency);

// The mean radial power over normalised frequencies in (0, below]: small for blue noise.
double LowFrequencyPower(const RadialSpectrum& spectrum, double below = 0.5);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_SPECTRAL_ANALYSIS_H_

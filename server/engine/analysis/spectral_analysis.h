// Randomness figures of a packing (paper section 4, Figure 8): the periodogram of the centres on
// the torus with its radial average and anisotropy (the conventions of Schlomer and Heck's PSA),
// and the bond-orientational order |psi6| that rises as a packing turns into a lattice.
#ifndef DISKTUNE_SERVER_ENGINE_ANALYSIS_SPECTRAL_ANALYSIS_H_
#define DISKTUNE_SERVER_ENGINE_ANALYSIS_SPECTRAL_ANALYSIS_H_

#include <cstddef>
#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "server/engine/base/run_control.h"
#include "server/engine/packing/packing.h"

namespace disktune {

struct OrientationalOrder {
  double global_psi6 = 0;      // |mean over disks of psi6_j|: 1 for a perfect lattice
  double mean_local_psi6 = 0;  // mean over disks of |psi6_j|
};

// psi6_j = (1/6) sum over the 6 nearest neighbours k of exp(6 i theta_jk). Needs >= 7 disks.
absl::StatusOr<OrientationalOrder> BondOrientationalOrder(const Packing& packing);

// P(f) = |sum_j exp(-2 pi i f.x_j / side)|^2 / N at every integer frequency f = (a, b) with
// a, b in [-m, m]: the spectrum image. P(0) = N; P(-f) = P(f).
struct Periodogram {
  int max_frequency = 0;  // m
  int64_t disk_count = 0;
  // Row-major, (2m + 1)^2 values: row b + m, column a + m.
  std::vector<double> power;

  int width() const { return 2 * max_frequency + 1; }
  double at(int a, int b) const {
    return power[static_cast<size_t>(b + max_frequency) * width() + (a + max_frequency)];
  }
};

// The periodogram on [-m, m]^2 (torus only: FAILED_PRECONDITION otherwise; m in [1, 4096]).
// Cost N (m + 1) (2 m + 1) complex multiply-adds (the half plane b >= 0; the rest mirrors it),
// memory 8 (2m + 1)^2 bytes. Polls `control` every few hundred disks of each block of frequency
// rows and returns its StopStatus() when told to stop.
absl::StatusOr<Periodogram> ComputePeriodogram(const Packing& packing, int max_frequency,
                                               const RunControl& control = RunControl());

struct RadialSpectrum {
  // Annulus k holds the integer frequencies f != 0 with k - 1/2 <= |f| < k + 1/2 (in units of
  // 1/side); its frequency is reported normalised as k / sqrt(N), as PSA does.
  std::vector<double> frequency;
  std::vector<double> power;          // mean of P(f) over the annulus
  std::vector<double> anisotropy_db;  // 10 log10(variance / mean^2) over the annulus
};

// The radial average of `periodogram` over annuli k = 1..m (each pair f, -f counted once).
RadialSpectrum RadialAverage(const Periodogram& periodogram);

// ComputePeriodogram, then RadialAverage.
absl::StatusOr<RadialSpectrum> RadialPeriodogram(const Packing& packing, int max_frequency,
                                                 const RunControl& control = RunControl());

// The mean radial power over normalised frequencies in (0, below]: small for blue noise.
double LowFrequencyPower(const RadialSpectrum& spectrum, double below = 0.5);

// The annulus of largest power (the first of equals); zeros for an empty spectrum.
struct SpectrumPeak {
  double frequency = 0;
  double power = 0;
};
SpectrumPeak PeakOf(const RadialSpectrum& spectrum);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_ANALYSIS_SPECTRAL_ANALYSIS_H_

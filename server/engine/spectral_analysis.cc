#include "server/engine/spectral_analysis.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <numbers>

#include "absl/strings/str_cat.h"
#include "server/engine/status_macros.h"

namespace disktune {

absl::StatusOr<OrientationalOrder> BondOrientationalOrder(const Packing& packing) {
  const int64_t n = packing.size();
  if (n < 7) return absl::FailedPreconditionError("psi6 needs at least 7 disks");
  std::complex<double> total = 0;
  double local_sum = 0;
  struct Near {
    double d2;
    Vector2 d;
  };
  std::vector<Near> near;
  for (int32_t j = 0; j < n; ++j) {
    // In a maximal packing the 6 nearest lie within a few radii; widen until 6 are found.
    for (double reach = 2.5 * packing.max_radius();; reach *= 2) {
      near.clear();
      packing.ForEachWithin(packing.center(j), reach, [&](int32_t k, Vector2 d) {
        if (k != j) near.push_back({SquaredLength(d), d});
      });
      if (near.size() >= 6 || reach > 4 * packing.domain().bounding_box().width()) break;
    }
    if (near.size() < 6) return absl::FailedPreconditionError("fewer than 6 neighbours found");
    std::partial_sort(near.begin(), near.begin() + 6, near.end(),
                      [](const Near& a, const Near& b) { return a.d2 < b.d2; });
    std::complex<double> psi = 0;
    for (int k = 0; k < 6; ++k) psi += std::polar(1.0, 6 * std::atan2(near[k].d.y, near[k].d.x));
    psi /= 6.0;
    total += psi;
    local_sum += std::abs(psi);
  }
  return OrientationalOrder{std::abs(total) / static_cast<double>(n),
                            local_sum / static_cast<double>(n)};
}

absl::StatusOr<Periodogram> ComputePeriodogram(const Packing& packing, int max_frequency,
                                               const RunControl& control) {
  if (!packing.domain().periodic()) {
    return absl::FailedPreconditionError("the periodogram is defined on the periodic square only");
  }
  if (max_frequency < 1 || max_frequency > 4096) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_frequency must be in [1, 4096], got ", max_frequency));
  }
  const int64_t n = packing.size();
  if (n == 0) return absl::FailedPreconditionError("the packing is empty");
  const int m = max_frequency;
  const int width = 2 * m + 1;
  const double side = packing.domain().side();
  Periodogram out;
  out.max_frequency = m;
  out.disk_count = n;
  out.power.assign(static_cast<size_t>(width) * width, 0.0);
  // Rows b >= 0 in blocks of kRows: one pass over the disks a block accumulates
  // sum_j exp(-2 pi i (a x_j + b y_j) / side) into kRows * width sums that stay in cache (the
  // whole half plane at once would stream megabytes per disk). Real and imaginary parts apart so
  // the inner loop vectorises. Powers of exp(-2 pi i x / side) by recurrence: one exp per disk.
  constexpr int kRows = 8;
  constexpr int32_t kPollDisks = 256;
  std::vector<double> cr(width), ci(width);
  std::vector<double> sr(static_cast<size_t>(kRows) * width), si(sr.size());
  const double inv_n = 1.0 / static_cast<double>(n);
  for (int b0 = 0; b0 <= m; b0 += kRows) {
    const int rows = std::min(kRows, m + 1 - b0);
    std::fill(sr.begin(), sr.end(), 0.0);
    std::fill(si.begin(), si.end(), 0.0);
    for (int32_t j = 0; j < n; ++j) {
      if (j % kPollDisks == 0 && control.ShouldStop()) return control.StopStatus();
      const Point2 p = packing.center(j);
      const std::complex<double> wx = std::polar(1.0, -2 * std::numbers::pi * p.x / side);
      std::complex<double> e = 1;
      cr[m] = 1;
      ci[m] = 0;
      for (int a = 1; a <= m; ++a) {
        e *= wx;
        cr[m + a] = cr[m - a] = e.real();
        ci[m + a] = e.imag();
        ci[m - a] = -e.imag();
      }
      const double ty = -2 * std::numbers::pi * p.y / side;
      const std::complex<double> wy = std::polar(1.0, ty);
      std::complex<double> y = std::polar(1.0, ty * b0);
      for (int r = 0; r < rows; ++r, y *= wy) {
        const double yr = y.real(), yi = y.imag();
        double* __restrict__ row_r = &sr[static_cast<size_t>(r) * width];
        double* __restrict__ row_i = &si[static_cast<size_t>(r) * width];
        const double* __restrict__ xr = cr.data();
        const double* __restrict__ xi = ci.data();
        for (int a = 0; a < width; ++a) {
          row_r[a] += xr[a] * yr - xi[a] * yi;
          row_i[a] += xr[a] * yi + xi[a] * yr;
        }
      }
    }
    for (int r = 0; r < rows; ++r) {
      const int b = b0 + r;
      for (int a = -m; a <= m; ++a) {
        const size_t k = static_cast<size_t>(r) * width + (a + m);
        const double power = (sr[k] * sr[k] + si[k] * si[k]) * inv_n;
        out.power[static_cast<size_t>(b + m) * width + (a + m)] = power;
        out.power[static_cast<size_t>(m - b) * width + (m - a)] = power;  // P(-f) = P(f)
      }
    }
    control.Report({"periodogram", n, std::min(1.0, (b0 + rows) / (m + 1.0))});
  }
  return out;
}

RadialSpectrum RadialAverage(const Periodogram& periodogram) {
  const int m = periodogram.max_frequency;
  std::vector<double> sum(m + 1, 0), sum2(m + 1, 0);
  std::vector<int> count(m + 1, 0);
  for (int b = 0; b <= m; ++b) {
    for (int a = -m; a <= m; ++a) {
      if (b == 0 && a <= 0) continue;  // f = 0 and the mirrored half of the b = 0 row
      const int k = static_cast<int>(std::lround(std::hypot(a, b)));
      if (k > m) continue;
      const double power = periodogram.at(a, b);
      sum[k] += power;
      sum2[k] += power * power;
      ++count[k];
    }
  }
  RadialSpectrum out;
  const double root_n = std::sqrt(static_cast<double>(periodogram.disk_count));
  for (int k = 1; k <= m; ++k) {
    if (count[k] == 0) continue;
    const double mean = sum[k] / count[k];
    const double variance = std::max(0.0, sum2[k] / count[k] - mean * mean);
    out.frequency.push_back(k / root_n);
    out.power.push_back(mean);
    out.anisotropy_db.push_back(mean > 0 && variance > 0 ? 10 * std::log10(variance / (mean * mean))
                                                         : -100.0);
  }
  return out;
}

absl::StatusOr<RadialSpectrum> RadialPeriodogram(const Packing& packing, int max_frequency,
                                                 const RunControl& control) {
  ASSIGN_OR_RETURN(const Periodogram periodogram,
                   ComputePeriodogram(packing, max_frequency, control));
  return RadialAverage(periodogram);
}

double LowFrequencyPower(const RadialSpectrum& spectrum, double below) {
  double sum = 0;
  int count = 0;
  for (size_t i = 0; i < spectrum.frequency.size(); ++i) {
    if (spectrum.frequency[i] > 0 && spectrum.frequency[i] <= below) {
      sum += spectrum.power[i];
      ++count;
    }
  }
  return count > 0 ? sum / count : 0;
}

}  // namespace disktune

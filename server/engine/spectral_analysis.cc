#include "server/engine/spectral_analysis.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <numbers>

#include "absl/strings/str_cat.h"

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

absl::StatusOr<RadialSpectrum> RadialPeriodogram(const Packing& packing, int max_frequency) {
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
  const double side = packing.domain().side();
  // Sum over disks of exp(-2 pi i (a x + b y) / side) for a in [-m, m], b in [0, m]; the half plane
  // suffices since P(-f) = P(f). Powers by recurrence: one exp per coordinate per disk.
  const int width = 2 * m + 1;
  std::vector<std::complex<double>> sums(static_cast<size_t>(width) * (m + 1), 0.0);
  std::vector<std::complex<double>> ex(width), ey(m + 1);
  for (int32_t j = 0; j < n; ++j) {
    const Point2 p = packing.center(j);
    const std::complex<double> wx = std::polar(1.0, -2 * std::numbers::pi * p.x / side);
    const std::complex<double> wy = std::polar(1.0, -2 * std::numbers::pi * p.y / side);
    ex[m] = 1;
    for (int a = 1; a <= m; ++a) {
      ex[m + a] = ex[m + a - 1] * wx;
      ex[m - a] = std::conj(ex[m + a]);
    }
    ey[0] = 1;
    for (int b = 1; b <= m; ++b) ey[b] = ey[b - 1] * wy;
    for (int b = 0; b <= m; ++b) {
      std::complex<double>* row = &sums[static_cast<size_t>(b) * width];
      const std::complex<double> y = ey[b];
      for (int a = 0; a < width; ++a) row[a] += ex[a] * y;
    }
  }
  std::vector<double> sum(m + 1, 0), sum2(m + 1, 0);
  std::vector<int> count(m + 1, 0);
  for (int b = 0; b <= m; ++b) {
    for (int a = -m; a <= m; ++a) {
      if (b == 0 && a <= 0) continue;  // f = 0 and the mirrored half of the b = 0 row
      const int k = static_cast<int>(std::lround(std::hypot(a, b)));
      if (k > m) continue;
      const double power =
          std::norm(sums[static_cast<size_t>(b) * width + (a + m)]) / static_cast<double>(n);
      sum[k] += power;
      sum2[k] += power * power;
      ++count[k];
    }
  }
  RadialSpectrum out;
  const double root_n = std::sqrt(static_cast<double>(n));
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

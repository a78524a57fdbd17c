#include "server/engine/analysis/spectral_analysis.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <numbers>

#include "absl/strings/str_cat.h"
#include "server/engine/base/status_macros.h"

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

namespace {

constexpr int kRows = 16;   // frequency rows b a pass over the disks
constexpr int kDisks = 4;   // disks a pass over the sums
constexpr int kChunk = 64;  // frequencies a a tile: the tile's sums and factors stay in L1

// sums[r][a] += sum over the block's disks d of x_d[a] y_d[r], complex, for r < kRows and
// a < width. x: kDisks rows of `width` (real and imaginary parts apart, so it vectorises);
// y: kDisks x kRows. Four disks a pass load and store each sum once per four terms; the tiles
// keep everything in L1. Cloned for AVX2 + FMA, picked at load time where the CPU has them (not
// under ThreadSanitizer, whose runtime is not up yet when the loader picks).
#if defined(__SANITIZE_THREAD__)
#define DISKTUNE_CLONE_FOR_AVX2
#else
#define DISKTUNE_CLONE_FOR_AVX2 __attribute__((target_clones("arch=haswell", "default")))
#endif
DISKTUNE_CLONE_FOR_AVX2 void AccumulateBlock(int width, const double* __restrict__ xr,
                                             const double* __restrict__ xi,
                                             const double* __restrict__ yr,
                                             const double* __restrict__ yi, double* __restrict__ sr,
                                             double* __restrict__ si) {
  const double* __restrict__ x0r = xr;
  const double* __restrict__ x0i = xi;
  const double* __restrict__ x1r = xr + width;
  const double* __restrict__ x1i = xi + width;
  const double* __restrict__ x2r = xr + 2 * width;
  const double* __restrict__ x2i = xi + 2 * width;
  const double* __restrict__ x3r = xr + 3 * width;
  const double* __restrict__ x3i = xi + 3 * width;
  for (int a0 = 0; a0 < width; a0 += kChunk) {
    const int a1 = std::min(width, a0 + kChunk);
    for (int r = 0; r < kRows; ++r) {
      double* __restrict__ out_r = sr + static_cast<size_t>(r) * width;
      double* __restrict__ out_i = si + static_cast<size_t>(r) * width;
      const double y0r = yr[r], y0i = yi[r];
      const double y1r = yr[kRows + r], y1i = yi[kRows + r];
      const double y2r = yr[2 * kRows + r], y2i = yi[2 * kRows + r];
      const double y3r = yr[3 * kRows + r], y3i = yi[3 * kRows + r];
      for (int a = a0; a < a1; ++a) {
        double re = out_r[a], im = out_i[a];
        re += x0r[a] * y0r - x0i[a] * y0i;
        im += x0r[a] * y0i + x0i[a] * y0r;
        re += x1r[a] * y1r - x1i[a] * y1i;
        im += x1r[a] * y1i + x1i[a] * y1r;
        re += x2r[a] * y2r - x2i[a] * y2i;
        im += x2r[a] * y2i + x2i[a] * y2r;
        re += x3r[a] * y3r - x3i[a] * y3i;
        im += x3r[a] * y3i + x3i[a] * y3r;
        out_r[a] = re;
        out_i[a] = im;
      }
    }
  }
}

// x[a + m] = exp(-2 pi i a t) for a in [-m, m], t = x / side: w^a by 16 interleaved chains
// (w^a = w^(a - 16) w^16), so the recurrence has independent steps and errors grow over m / 16
// steps only; the negative half is the conjugate.
void FillPowers(double t, int m, double* xr, double* xi) {
  constexpr int kChains = 16;
  const std::complex<double> w = std::polar(1.0, -2 * std::numbers::pi * t);
  std::complex<double> p = 1;
  const int head = std::min(m, kChains - 1);
  for (int a = 0; a <= head; ++a) {
    xr[m + a] = p.real();
    xi[m + a] = p.imag();
    p *= w;
  }
  // p = w^(head + 1) = w^16 when m >= 15.
  const double sr = p.real(), si = p.imag();
  for (int a = kChains; a <= m; ++a) {
    const double ur = xr[m + a - kChains], ui = xi[m + a - kChains];
    xr[m + a] = ur * sr - ui * si;
    xi[m + a] = ur * si + ui * sr;
  }
  for (int a = 1; a <= m; ++a) {
    xr[m - a] = xr[m + a];
    xi[m - a] = -xi[m + a];
  }
}

}  // namespace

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
  // whole half plane at once would stream megabytes per disk). The last block's rows past m and
  // the last disk block's missing disks (y = 0) are computed and dropped.
  constexpr int32_t kPollBlocks = 64;
  std::vector<double> xr(static_cast<size_t>(kDisks) * width, 0.0), xi(xr.size(), 0.0);
  std::vector<double> sr(static_cast<size_t>(kRows) * width), si(sr.size());
  double yr[kDisks * kRows], yi[kDisks * kRows];
  const double inv_n = 1.0 / static_cast<double>(n);
  for (int b0 = 0; b0 <= m; b0 += kRows) {
    std::fill(sr.begin(), sr.end(), 0.0);
    std::fill(si.begin(), si.end(), 0.0);
    for (int64_t j0 = 0, block = 0; j0 < n; j0 += kDisks, ++block) {
      if (block % kPollBlocks == 0 && control.ShouldStop()) return control.StopStatus();
      for (int d = 0; d < kDisks; ++d) {
        if (j0 + d >= n) {
          std::fill(yr + d * kRows, yr + (d + 1) * kRows, 0.0);
          std::fill(yi + d * kRows, yi + (d + 1) * kRows, 0.0);
          continue;
        }
        const Point2 p = packing.center(static_cast<int32_t>(j0 + d));
        FillPowers(p.x / side, m, &xr[static_cast<size_t>(d) * width],
                   &xi[static_cast<size_t>(d) * width]);
        const double ty = -2 * std::numbers::pi * p.y / side;
        const std::complex<double> wy = std::polar(1.0, ty);
        std::complex<double> y = std::polar(1.0, ty * b0);
        for (int r = 0; r < kRows; ++r, y *= wy) {
          yr[d * kRows + r] = y.real();
          yi[d * kRows + r] = y.imag();
        }
      }
      AccumulateBlock(width, xr.data(), xi.data(), yr, yi, sr.data(), si.data());
    }
    const int rows = std::min(kRows, m + 1 - b0);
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

SpectrumPeak PeakOf(const RadialSpectrum& spectrum) {
  SpectrumPeak peak;
  for (size_t k = 0; k < spectrum.power.size(); ++k) {
    if (k == 0 || spectrum.power[k] > peak.power) {
      peak.power = spectrum.power[k];
      peak.frequency = spectrum.frequency[k];
    }
  }
  return peak;
}

}  // namespace disktune

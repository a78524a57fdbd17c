#include "server/engine/analysis/spectral_analysis.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>

#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"

namespace disktune {
namespace {

Packing EmptyTorusPacking(double r) {
  const Domain domain = *Domain::PeriodicSquare(1.0);
  return Packing(domain, *SizingFunction::Uniform(r)->BindTo(domain));
}

TEST(SpectralAnalysisTest, SquareGridHasPowerOnlyAtItsLatticeFrequencies) {
  Packing packing = EmptyTorusPacking(0.1);
  constexpr int kN = 8;
  for (int y = 0; y < kN; ++y) {
    for (int x = 0; x < kN; ++x) packing.Add({(x + 0.25) / kN, (y + 0.5) / kN});
  }
  auto spectrum = RadialPeriodogram(packing, 12);
  ASSERT_TRUE(spectrum.ok()) << spectrum.status();
  // P(f) = N where both components are multiples of 8, else 0: the annulus k = 8 holds f = (8, 0)
  // and (0, 8) (and their mirrors) among its frequencies; every other annulus up to 11 is dark.
  for (size_t i = 0; i < spectrum->frequency.size(); ++i) {
    const int k = static_cast<int>(std::lround(spectrum->frequency[i] * kN));
    if (k == 8) {
      EXPECT_GT(spectrum->power[i], 1.0);
    } else if (k < 11) {
      EXPECT_NEAR(spectrum->power[i], 0.0, 1e-9) << "annulus " << k;
    }
  }
  EXPECT_NEAR(spectrum->frequency.front(), 1.0 / kN, 1e-12);  // normalised by sqrt(N) = 8
}

TEST(SpectralAnalysisTest, OneDiskIsWhite) {
  Packing packing = EmptyTorusPacking(0.1);
  packing.Add({0.3, 0.7});
  auto spectrum = RadialPeriodogram(packing, 5);
  ASSERT_TRUE(spectrum.ok());
  for (const double p : spectrum->power) EXPECT_NEAR(p, 1.0, 1e-12);
}

TEST(SpectralAnalysisTest, MpsIsBlueNoiseWithLowOrder) {
  const Domain domain = *Domain::PeriodicSquare(1.0);
  auto packing =
      SampleMaximalPoissonDisks(domain, *SizingFunction::Uniform(0.02)->BindTo(domain), 3);
  ASSERT_TRUE(packing.ok());
  const int m = static_cast<int>(2.5 * std::sqrt(static_cast<double>(packing->size())));
  auto spectrum = RadialPeriodogram(*packing, m);
  ASSERT_TRUE(spectrum.ok());
  EXPECT_LT(LowFrequencyPower(*spectrum, 0.5), 0.1);
  // The peak of the radial power (blue noise) lies near 1.1 sqrt(N) (issue 4).
  const size_t peak =
      std::max_element(spectrum->power.begin(), spectrum->power.end()) - spectrum->power.begin();
  EXPECT_GT(spectrum->frequency[peak], 0.9);
  EXPECT_LT(spectrum->frequency[peak], 1.4);
  auto order = BondOrientationalOrder(*packing);
  ASSERT_TRUE(order.ok());
  EXPECT_LT(order->global_psi6, 0.05);
  EXPECT_GT(order->mean_local_psi6, 0.2);
  EXPECT_LT(order->mean_local_psi6, 0.7);
}

TEST(SpectralAnalysisTest, TriangularLatticeHasPsi6NearOne) {
  // 26 columns a = 1/26 apart and 30 rows 1/30 apart: within 0.1% of equilateral, periodic.
  Packing packing = EmptyTorusPacking(0.03);
  for (int row = 0; row < 30; ++row) {
    for (int col = 0; col < 26; ++col) {
      packing.Add({(col + 0.5 * (row % 2)) / 26.0, row / 30.0});
    }
  }
  auto order = BondOrientationalOrder(packing);
  ASSERT_TRUE(order.ok());
  // |psi6| = 1 for the equilateral lattice; the 0.07% stretch of the rows leaves 1 - 1e-5.
  EXPECT_GT(order->global_psi6, 0.9999);
  EXPECT_GT(order->mean_local_psi6, 0.9999);
  EXPECT_LE(order->mean_local_psi6, 1 + 1e-12);
}

TEST(SpectralAnalysisTest, RejectsPolygonsAndBadFrequencies) {
  const Domain square = *Domain::FromWkt("POLYGON ((0 0, 1 0, 1 1, 0 1, 0 0))");
  Packing packing(square, *SizingFunction::Uniform(0.1)->BindTo(square));
  packing.Add({0.5, 0.5});
  EXPECT_EQ(RadialPeriodogram(packing, 4).status().code(), absl::StatusCode::kFailedPrecondition);
  Packing torus = EmptyTorusPacking(0.1);
  torus.Add({0.5, 0.5});
  EXPECT_EQ(RadialPeriodogram(torus, 0).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(BondOrientationalOrder(torus).status().code(), absl::StatusCode::kFailedPrecondition);
}

TEST(SpectralAnalysisTest, CommensurateLatticeHasPowerNExactlyAtItsReciprocalLattice) {
  // Basis (1/n, 0), (1/(2n), 1/m) with n = 7, m = 8 (m even, so it closes on the unit torus):
  // P(a, b) = N when f.v is an integer for every lattice vector v, i.e. a = n k and
  // k / 2 + b / m is an integer; 0 elsewhere (the sum runs over a group's characters).
  constexpr int kCols = 7, kRows = 8;
  Packing packing = EmptyTorusPacking(0.01);
  for (int v = 0; v < kRows; ++v) {
    for (int u = 0; u < kCols; ++u) {
      packing.Add(packing.domain().Wrap({0.03 + (u + 0.5 * v) / kCols, 0.01 + v / double(kRows)}));
    }
  }
  const double n = kCols * kRows;
  constexpr int kM = 20;
  auto periodogram = ComputePeriodogram(packing, kM);
  ASSERT_TRUE(periodogram.ok()) << periodogram.status();
  ASSERT_EQ(periodogram->width(), 2 * kM + 1);
  ASSERT_EQ(periodogram->power.size(), static_cast<size_t>((2 * kM + 1) * (2 * kM + 1)));
  int peaks = 0;
  for (int b = -kM; b <= kM; ++b) {
    for (int a = -kM; a <= kM; ++a) {
      const bool reciprocal = a % kCols == 0 && ((a / kCols) * kRows + 2 * b) % (2 * kRows) == 0;
      if (reciprocal) {
        EXPECT_NEAR(periodogram->at(a, b), n, 1e-9 * n) << a << ", " << b;
        ++peaks;
      } else {
        EXPECT_NEAR(periodogram->at(a, b), 0.0, 1e-9) << a << ", " << b;
      }
      EXPECT_EQ(periodogram->at(-a, -b), periodogram->at(a, b)) << a << ", " << b;
    }
  }
  // a in {0, +-7, +-14} (k even: b = 0, +-8, +-16; k odd: b = +-4, +-12, +-20).
  EXPECT_EQ(peaks, 3 * 5 + 2 * 6);
  // The radial average is built from the same image.
  const RadialSpectrum from_image = RadialAverage(*periodogram);
  auto direct = RadialPeriodogram(packing, kM);
  ASSERT_TRUE(direct.ok());
  EXPECT_EQ(from_image.power, direct->power);
  EXPECT_EQ(from_image.anisotropy_db, direct->anisotropy_db);
}

TEST(SpectralAnalysisTest, PeriodogramStopsAtCancelAndDeadline) {
  const Domain domain = *Domain::PeriodicSquare(1.0);
  auto packing =
      SampleMaximalPoissonDisks(domain, *SizingFunction::Uniform(0.01)->BindTo(domain), 2);
  ASSERT_TRUE(packing.ok());
  const std::atomic<bool> cancelled{true};
  const RunControl cancel(RunControl::Clock::time_point::max(), &cancelled);
  EXPECT_EQ(ComputePeriodogram(*packing, 64, cancel).status().code(), absl::StatusCode::kCancelled);
  // About 7000 * 1025 * 2049 = 1.5e10 multiply-adds (several seconds); a 50 ms deadline stops
  // it within one poll.
  const auto start = RunControl::Clock::now();
  const RunControl deadline(start + std::chrono::milliseconds(50), nullptr);
  EXPECT_EQ(RadialPeriodogram(*packing, 1024, deadline).status().code(),
            absl::StatusCode::kDeadlineExceeded);
  EXPECT_LT(RunControl::Clock::now() - start, std::chrono::seconds(2));
}

}  // namespace
}  // namespace disktune

namespace disktune {
namespace {

// PSA's anisotropy of one periodogram is 0 dB where the power in an annulus is isotropic noise
// (exponentially distributed: variance = mean^2). MPS is flat there at every frequency past the
// low-frequency hole, as the literature's plots show (issue 4).
TEST(SpectralAnalysisTest, MpsAnisotropyIsFlat) {
  const Domain domain = *Domain::PeriodicSquare(1.0);
  for (const uint64_t seed : {1u, 2u, 3u}) {
    auto packing =
        SampleMaximalPoissonDisks(domain, *SizingFunction::Uniform(0.02)->BindTo(domain), seed);
    ASSERT_TRUE(packing.ok());
    const int m = static_cast<int>(2.5 * std::sqrt(static_cast<double>(packing->size())));
    auto spectrum = RadialPeriodogram(*packing, m);
    ASSERT_TRUE(spectrum.ok());
    double low = 0, high = 0;
    int n_low = 0, n_high = 0;
    for (size_t i = 0; i < spectrum->frequency.size(); ++i) {
      const double f = spectrum->frequency[i], a = spectrum->anisotropy_db[i];
      if (f < 0.5) continue;
      EXPECT_GT(a, -4.0) << "annulus at " << f;
      EXPECT_LT(a, 3.0) << "annulus at " << f;
      (f < 1.5 ? low : high) += a;
      ++(f < 1.5 ? n_low : n_high);
    }
    ASSERT_GT(n_low, 10);
    ASSERT_GT(n_high, 10);
    EXPECT_NEAR(low / n_low, 0.0, 1.0) << "seed " << seed;
    EXPECT_NEAR(high / n_high, 0.0, 1.0) << "seed " << seed;
  }
}

}  // namespace
}  // namespace disktune

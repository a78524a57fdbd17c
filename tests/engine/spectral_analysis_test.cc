#include "server/engine/spectral_analysis.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "server/engine/domain.h"
#include "server/engine/maximal_poisson_disk_sampling.h"
#include "server/engine/sizing_function.h"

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
  EXPECT_GT(order->global_psi6, 0.99);
  EXPECT_GT(order->mean_local_psi6, 0.99);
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

}  // namespace
}  // namespace disktune

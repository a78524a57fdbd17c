// Issue 14's acceptance in the engine: fibre RVEs tuned from MPS to a fibre volume fraction reach
// it within one fibre, conflict-free and maximal at every slice, and at Vf 0.67 stay random
// (global |psi6| below 0.1, low-frequency power no higher than the MPS they came from).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <numbers>

#include "server/engine/analysis/spectral_analysis.h"
#include "server/engine/tuning/density_tuner.h"
#include "server/engine/tuning/fibre_parameters.h"
#include "tests/engine/packing_test_util.h"

namespace disktune {
namespace {

// About 1365 fibres at Vf 0.67 on the unit torus.
constexpr double kFibreRadius = 0.0125;
constexpr int kSeeds = 10;

double LowFrequency(const Packing& packing) {
  const auto spectrum = RadialPeriodogram(packing, 40);
  EXPECT_TRUE(spectrum.ok()) << spectrum.status();
  return LowFrequencyPower(*spectrum);
}

TEST(FibreParametersTest, VolumeFractionIsTheDensityScaled) {
  const FibreParameters fibres{0.01, 0.0005};
  EXPECT_DOUBLE_EQ(fibres.sampling_radius(), 0.0205);
  EXPECT_NEAR(fibres.volume_fraction_per_density(), std::pow(0.02 / 0.0205, 2), 1e-15);
  EXPECT_NEAR(DensityForVolumeFraction(fibres, 0.67) * fibres.volume_fraction_per_density(), 0.67,
              1e-15);
  // One disk's density is one fibre's Vf.
  const double disk = std::numbers::pi * 0.0205 * 0.0205 / 4;
  EXPECT_NEAR(disk * fibres.volume_fraction_per_density(), std::numbers::pi * 1e-4, 1e-18);
  EXPECT_NEAR(FibreVolumeFraction(fibres, 100, 2.0), 100 * std::numbers::pi * 1e-4 / 2, 1e-15);
  EXPECT_NEAR(DensestVolumeFraction(fibres), kDensestDensity * std::pow(0.02 / 0.0205, 2), 1e-15);
  EXPECT_NEAR(DensestVolumeFraction({0.01, 0}), kDensestDensity, 1e-15);
  EXPECT_TRUE(ValidateFibreParameters(fibres).ok());
  EXPECT_FALSE(ValidateFibreParameters({0, 0}).ok());
  EXPECT_FALSE(ValidateFibreParameters({0.01, -1e-3}).ok());
  EXPECT_FALSE(ValidateFibreParameters({0.01, std::nan("")}).ok());
}

TEST(FibreTuningTest, ReachesTheVolumeFractionWithinOneFibreOverTenSeeds) {
  for (const double gap : {0.0, 0.05 * kFibreRadius}) {
    const FibreParameters fibres{kFibreRadius, gap};
    const double one_fibre = std::numbers::pi * kFibreRadius * kFibreRadius;  // A = 1
    for (const double vf : {0.60, 0.67, 0.70}) {
      for (uint64_t seed = 1; seed <= kSeeds; ++seed) {
        const std::string where = "g = " + std::to_string(gap) + ", Vf " + std::to_string(vf) +
                                  ", seed " + std::to_string(seed);
        Packing packing = Mps(Torus(), fibres.sampling_radius(), seed);
        const double mps_low = vf == 0.67 ? LowFrequency(packing) : 0;
        TuningOptions options;
        options.target_density = DensityForVolumeFraction(fibres, vf);
        options.seed = seed;
        auto tuner = DensityTuner::Create(packing, options);
        ASSERT_TRUE(tuner.ok()) << tuner.status();
        std::optional<TuningResult> result;
        while (!result.has_value()) {
          // Verified after every slice of a few milliseconds, as the service reports them.
          result = tuner->Run(packing, RunControl(),
                              RunControl::Clock::now() + std::chrono::milliseconds(3));
          ExpectValid(packing, where);
        }
        EXPECT_EQ(result->stop, TuningStop::kTargetReached) << where;
        const double reached = FibreVolumeFraction(fibres, packing.size(), 1.0);
        EXPECT_LE(std::abs(reached - vf), one_fibre * (1 + 1e-9)) << where << ": Vf " << reached;
        if (vf == 0.67) {
          const auto order = BondOrientationalOrder(packing);
          ASSERT_TRUE(order.ok());
          EXPECT_LT(order->global_psi6, 0.1) << where;
          EXPECT_LE(LowFrequency(packing), mps_low) << where;
        }
      }
    }
  }
}

}  // namespace
}  // namespace disktune

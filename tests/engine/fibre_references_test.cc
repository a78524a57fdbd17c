#include "server/engine/sampling/fibre_references.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "server/engine/packing/packing_verifier.h"

namespace disktune {
namespace {

double VolumeFraction(const FibreReference& ref) {
  const double side = ref.packing.domain().side();
  return static_cast<double>(ref.packing.size()) * std::numbers::pi * ref.fibre_radius *
         ref.fibre_radius / (side * side);
}

// No two fibres overlap: centres at least 2 R apart (the verifier's conflict rule at r = 2R + g).
void ExpectNoOverlap(const FibreReference& ref) {
  const auto stats = VerifyPacking(ref.packing);
  ASSERT_TRUE(stats.ok()) << stats.status();
  EXPECT_TRUE(stats->conflict_free) << stats->min_distance_ratio;
}

TEST(FibreReferencesTest, LatticesHaveTheExactVolumeFraction) {
  for (const double vf : {0.5, 0.6, 0.67, 0.7}) {
    const auto hex = HexagonalFibreLattice(1.0, vf, 1000);
    ASSERT_TRUE(hex.ok()) << hex.status();
    EXPECT_NEAR(VolumeFraction(*hex), vf, 1e-12);
    EXPECT_NEAR(static_cast<double>(hex->packing.size()), 1000, 40);
    ExpectNoOverlap(*hex);
    const auto square = SquareFibreLattice(1.0, vf, 1000);
    ASSERT_TRUE(square.ok()) << square.status();
    EXPECT_NEAR(VolumeFraction(*square), vf, 1e-12);
    ExpectNoOverlap(*square);
  }
  // A square lattice holds at most pi / 4.
  EXPECT_EQ(SquareFibreLattice(1.0, 0.8, 1000).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(HexagonalFibreLattice(1.0, 0.8, 1000).ok());
}

TEST(FibreReferencesTest, RsaStallsBelowTheTargetsOfComposites) {
  const double r = 0.0125;
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const auto rsa = RandomSequentialAdsorption(1.0, r, 0.0, 0.67, 2'000'000, seed);
    ASSERT_TRUE(rsa.ok()) << rsa.status();
    const double vf = VolumeFraction(*rsa);
    EXPECT_GT(vf, 0.45);
    EXPECT_LT(vf, 0.55);
    ExpectNoOverlap(*rsa);
    // A low target is reached and the drops stop there.
    const auto low = RandomSequentialAdsorption(1.0, r, 0.05 * r, 0.3, 2'000'000, seed);
    ASSERT_TRUE(low.ok());
    EXPECT_NEAR(VolumeFraction(*low), 0.3, std::numbers::pi * r * r);
    ExpectNoOverlap(*low);
  }
}

}  // namespace
}  // namespace disktune

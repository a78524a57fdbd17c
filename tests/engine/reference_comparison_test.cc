// CompareWithInitial (Table 3's vertex-count change and distances) and PeakOf (the spectrum's
// peak), the figures GetMesh and Analyze report.
#include "server/engine/analysis/reference_comparison.h"

#include <cmath>
#include <vector>

#include "gtest/gtest.h"
#include "server/engine/analysis/spectral_analysis.h"

namespace disktune {
namespace {

TEST(ReferenceComparisonTest, CountsAndDistancesAgainstTheInitialState) {
  const Domain torus = *Domain::PeriodicSquare(1);
  const std::vector<Point2> initial = {{0.1, 0.1}, {0.5, 0.5}, {0.9, 0.2}, {0.3, 0.8}};
  // One disk gone, one moved by 0.03, one across the periodic border (0.99 is 0.02 from 0.01).
  const std::vector<Point2> tuned = {{0.1, 0.13}, {0.5, 0.5}, {0.9, 0.2}};
  absl::StatusOr<ReferenceComparison> c = CompareWithInitial(torus, tuned, initial);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->initial_vertex_count, 4);
  EXPECT_EQ(c->vertex_count, 3);
  EXPECT_DOUBLE_EQ(c->vertex_count_change_percent, -25);
  ASSERT_TRUE(c->distance.has_value());
  EXPECT_NEAR(c->distance->a_to_b.max, 0.03, 1e-12);
  EXPECT_GT(c->distance->hausdorff, 0.03);  // (0.3, 0.8) is far from every tuned centre
  EXPECT_DOUBLE_EQ(c->distance->diagonal, std::sqrt(2.0));

  // Unchanged: no change and zero distances.
  absl::StatusOr<ReferenceComparison> same = CompareWithInitial(torus, initial, initial);
  ASSERT_TRUE(same.ok());
  EXPECT_EQ(same->vertex_count_change_percent, 0);
  EXPECT_EQ(same->distance->hausdorff, 0);
}

TEST(ReferenceComparisonTest, EmptySetsHaveNoDistance) {
  const Domain torus = *Domain::PeriodicSquare(1);
  const std::vector<Point2> some = {{0.5, 0.5}};
  absl::StatusOr<ReferenceComparison> c = CompareWithInitial(torus, {}, some);
  ASSERT_TRUE(c.ok());
  EXPECT_DOUBLE_EQ(c->vertex_count_change_percent, -100);
  EXPECT_FALSE(c->distance.has_value());
  absl::StatusOr<ReferenceComparison> none = CompareWithInitial(torus, some, {});
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->vertex_count_change_percent, 0);
  EXPECT_FALSE(none->distance.has_value());
}

TEST(SpectrumPeakTest, TheFirstLargestAnnulus) {
  RadialSpectrum spectrum;
  spectrum.frequency = {0.1, 0.2, 0.3, 0.4};
  spectrum.power = {0.5, 2.0, 2.0, 1.0};
  const SpectrumPeak peak = PeakOf(spectrum);
  EXPECT_EQ(peak.frequency, 0.2);
  EXPECT_EQ(peak.power, 2.0);
  const SpectrumPeak empty = PeakOf(RadialSpectrum());
  EXPECT_EQ(empty.frequency, 0);
  EXPECT_EQ(empty.power, 0);
}

}  // namespace
}  // namespace disktune

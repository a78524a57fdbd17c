#include "server/engine/analysis/fibre_descriptors.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "server/engine/sampling/fibre_references.h"
#include "tests/engine/packing_test_util.h"

namespace disktune {
namespace {

constexpr double kPi = std::numbers::pi;

// The area of disk ∩ box by the midpoint rule on a fine grid.
double NumericArea(Point2 c, double r, const Box2& box, int n = 2000) {
  const double hx = box.width() / n, hy = box.height() / n;
  int64_t inside = 0;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double x = box.lo.x + (i + 0.5) * hx, y = box.lo.y + (j + 0.5) * hy;
      if ((x - c.x) * (x - c.x) + (y - c.y) * (y - c.y) <= r * r) ++inside;
    }
  }
  return static_cast<double>(inside) * hx * hy;
}

TEST(DiskBoxIntersectionAreaTest, WholeHalfQuarterAndNone) {
  const Point2 c{0.3, -0.2};
  const double r = 0.7;
  EXPECT_NEAR(DiskBoxIntersectionArea(c, r, {{-5, -5}, {5, 5}}), kPi * r * r, 1e-14);
  EXPECT_NEAR(DiskBoxIntersectionArea(c, r, {{0.3, -5}, {5, 5}}), kPi * r * r / 2, 1e-14);
  EXPECT_NEAR(DiskBoxIntersectionArea(c, r, {{0.3, -0.2}, {5, 5}}), kPi * r * r / 4, 1e-14);
  EXPECT_EQ(DiskBoxIntersectionArea(c, r, {{1.1, -5}, {5, 5}}), 0);
}

TEST(DiskBoxIntersectionAreaTest, MatchesNumericIntegrationOnCutBoxes) {
  const Point2 c{0, 0};
  for (const Box2& box : {Box2{{-0.3, -0.9}, {0.5, 0.2}}, Box2{{0.2, 0.1}, {2, 2}},
                          Box2{{-2, -0.95}, {-0.1, 0.4}}, Box2{{-0.6, 0.5}, {0.7, 0.8}}}) {
    EXPECT_NEAR(DiskBoxIntersectionArea(c, 1.0, box), NumericArea(c, 1.0, box), 2e-5)
        << box.lo.x << " " << box.lo.y << " " << box.hi.x << " " << box.hi.y;
  }
}

TEST(FibreDescriptorsTest, SquareLatticeIsRegular) {
  const auto lattice = SquareFibreLattice(1.0, 0.5, 400);
  ASSERT_TRUE(lattice.ok()) << lattice.status();
  FibreDescriptorOptions options;
  options.fibre_radius = lattice->fibre_radius;
  const auto d = ComputeFibreDescriptors(lattice->packing, options);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_NEAR(d->volume_fraction, 0.5, 1e-12);
  for (int k = 0; k < 2; ++k) {  // four neighbours at the spacing 1/20
    EXPECT_NEAR(d->nearest[k].mean, 0.05, 1e-12);
    EXPECT_NEAR(d->nearest[k].sd, 0, 1e-9);
  }
  EXPECT_NEAR(d->voronoi_area_cv, 0, 1e-9);
  EXPECT_NEAR(d->voronoi_area_total, 1.0, 1e-12);
  // The nearest neighbour lies along an axis: 0 or 90 degrees.
  const int bins = options.orientation_bins;
  EXPECT_EQ(d->orientation.counts[0] + d->orientation.counts[bins / 2], 400);
  // K jumps to 4 neighbours at the spacing: K = A * 4 / (N - 1) just past it.
  for (size_t k = 0; k < d->ripley_distance.size(); ++k) {
    const double t = d->ripley_distance[k];
    if (t < 0.05 * (1 - 1e-9)) {
      EXPECT_EQ(d->ripley_k[k], 0) << t;
    }
    if (t > 0.05 * (1 + 1e-9) && t < 0.05 * std::sqrt(2.0) * (1 - 1e-9)) {
      EXPECT_NEAR(d->ripley_k[k], 4.0 / 399, 1e-12) << t;
    }
  }
  for (const LocalVolumeFraction& w : d->local_volume_fraction) EXPECT_NEAR(w.mean, 0.5, 1e-12);
}

TEST(FibreDescriptorsTest, MpsSumsUpAndIsIsotropic) {
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const Packing packing = Mps(Torus(), 0.03, seed);
    FibreDescriptorOptions options;
    options.fibre_radius = 0.015;
    const auto d = ComputeFibreDescriptors(packing, options);
    ASSERT_TRUE(d.ok()) << d.status();
    const double vf = static_cast<double>(packing.size()) * kPi * 0.015 * 0.015;
    EXPECT_NEAR(d->volume_fraction, vf, 1e-12);
    EXPECT_NEAR(d->voronoi_area_total, 1.0, 1e-9);
    EXPECT_GT(d->voronoi_area_cv, 0.02);
    EXPECT_LT(d->voronoi_area_cv, 0.3);
    // Centres are at least r apart: no pair below r, and the k-th neighbours in order.
    EXPECT_GE(d->nearest[0].min, 0.03 * (1 - 1e-9));
    EXPECT_LE(d->nearest[0].mean, d->nearest[1].mean);
    EXPECT_LE(d->nearest[1].mean, d->nearest[2].mean);
    EXPECT_LT(d->nearest[2].max, 2 * 0.03);  // maximal: three neighbours within 2r
    for (size_t k = 0; k < d->ripley_distance.size(); ++k) {
      if (d->ripley_distance[k] < 0.03 * (1 - 1e-9)) {
        EXPECT_EQ(d->ripley_k[k], 0);
      }
    }
    EXPECT_LT(d->ripley_l_minus_r.front(), 0);  // repulsion at short range
    EXPECT_LT(d->orientation_order, 0.1);
    // The windows tile the torus: their mean is the global Vf, and larger windows vary less.
    ASSERT_GE(d->local_volume_fraction.size(), 3u);
    for (size_t k = 0; k < d->local_volume_fraction.size(); ++k) {
      const LocalVolumeFraction& w = d->local_volume_fraction[k];
      EXPECT_NEAR(w.mean, vf, 1e-12);
      EXPECT_GT(w.sd, 0);
      EXPECT_LE(w.min, w.mean);
      EXPECT_GE(w.max, w.mean);
      if (k > 0) {
        EXPECT_LT(w.sd, d->local_volume_fraction[k - 1].sd);
      }
    }
  }
}

TEST(FibreDescriptorsTest, RefusesPolygonsAndBadOptions) {
  const Domain square = *Domain::FromWkt("POLYGON ((0 0, 1 0, 1 1, 0 1))");
  const Packing polygon = Mps(square, 0.05, 1);
  FibreDescriptorOptions options;
  options.fibre_radius = 0.025;
  EXPECT_EQ(ComputeFibreDescriptors(polygon, options).status().code(),
            absl::StatusCode::kFailedPrecondition);
  const Packing torus = Mps(Torus(), 0.05, 1);
  options.fibre_radius = 0;
  EXPECT_EQ(ComputeFibreDescriptors(torus, options).status().code(),
            absl::StatusCode::kInvalidArgument);
  options.fibre_radius = 0.025;
  options.ripley_max_distance = 0.6;
  EXPECT_EQ(ComputeFibreDescriptors(torus, options).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace disktune

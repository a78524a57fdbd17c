// The corners at which no valid packing has a non-obtuse mesh (sharp_corners.h).
#include "server/engine/nonobtuse/sharp_corners.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "server/engine/sampling/boundary_sampling.h"
#include "tests/engine/packing_test_util.h"

namespace disktune {
namespace {

TEST(SharpCornersTest, InteriorAnglesFollowTheDomainSide) {
  const Domain l_shape = FromWktFile("l_shape_holes.wkt");
  // Outer ring: five corners of 90 degrees and the re-entrant one of 270; holes: 90 each, seen
  // from the domain around them.
  double outer = 0;
  for (size_t i = 0; i < l_shape.polygons()[0].rings[0].size(); ++i) {
    outer += InteriorAngleDeg(l_shape.polygons()[0].rings[0], i);
  }
  EXPECT_NEAR(outer, (6 - 2) * 180.0, 1e-9);
  for (size_t h = 1; h < l_shape.polygons()[0].rings.size(); ++h) {
    const Ring& hole = l_shape.polygons()[0].rings[h];
    for (size_t i = 0; i < hole.size(); ++i) EXPECT_NEAR(InteriorAngleDeg(hole, i), 270, 1e-9);
  }
}

// The corners forcing an obtuse triangle in a boundary-conforming packing of `domain`.
std::vector<SharpCorner> Forced(const Domain& domain, const SizingFunction& sizing) {
  auto packing = SampleBoundaryConformingPacking(domain, sizing, 1);
  EXPECT_TRUE(packing.ok()) << packing.status();
  return packing.ok() ? CornersForcingObtuse(*packing) : std::vector<SharpCorner>{};
}

TEST(SharpCornersTest, TheCombsToothTipsAndNothingElse) {
  const Domain comb = FromWktFile("comb.wkt");
  for (const double r : {0.01, 0.02}) {
    SCOPED_TRACE("r " + std::to_string(r));
    const std::vector<SharpCorner> corners =
        Forced(comb, *SizingFunction::Uniform(r)->BindTo(comb));
    ASSERT_EQ(corners.size(), 5u);  // the five tooth tips at y = 0.9
    for (const SharpCorner& c : corners) {
      EXPECT_DOUBLE_EQ(c.at.y, 0.9);
      EXPECT_NEAR(c.angle_deg, 2 * std::atan(0.05 / 0.7) * 180 / std::numbers::pi, 1e-9);
      EXPECT_NEAR(c.bound_deg, 30, 1e-6);  // equal disks: asin(1/2), less the tolerances
    }
  }
  // The radial sizing of issue 11's comb case is capped at 0.02 around the tips: the same five.
  EXPECT_EQ(
      Forced(comb, *SizingFunction::Radial({0.5, 0.5}, 0.005, 0.05, 0.005, 0.02)->BindTo(comb))
          .size(),
      5u);
  for (const std::string name : {"l_shape_holes.wkt", "annulus_notch.wkt"}) {
    const Domain domain = FromWktFile(name);
    EXPECT_TRUE(Forced(domain, *SizingFunction::Uniform(0.01)->BindTo(domain)).empty()) << name;
  }
  EXPECT_TRUE(CornersForcingObtuse(Mps(Torus(), 0.01, 1)).empty());
}

TEST(SharpCornersTest, VariableRadiiLowerTheBound) {
  // A 20-degree wedge: sharp for equal disks (bound 30); with radii growing fast across it the
  // bound asin(r_min / (2 r_max)) falls under 20 and the corner is no longer forced by it.
  const double t = 20 * std::numbers::pi / 180;
  const Domain wedge =
      *Domain::Polygonal({Polygon{{Ring{{0, 0}, {1, 0}, {std::cos(t), std::sin(t)}}}}});
  const std::vector<SharpCorner> uniform =
      Forced(wedge, *SizingFunction::Uniform(0.02)->BindTo(wedge));
  ASSERT_EQ(uniform.size(), 1u);
  EXPECT_EQ(uniform[0].at, (Point2{0, 0}));
  EXPECT_TRUE(Forced(wedge, *SizingFunction::Radial({0, 0}, 0.005, 1.0, 0.005, 0.05)->BindTo(wedge))
                  .empty());
}

TEST(SharpCornersTest, NoCertificateWhereAnotherBoundaryIsNear) {
  // A 9.5-degree spike whose tip (0.5, 0.9) faces a second polygon: a disk there, behind the
  // boundary, may cover a tip triangle's circumcentre, so the bound proves nothing at 0.02 away;
  // at 0.2 away the tip is certified.
  const auto spike_and_block = [](double gap) {
    const double y = 0.9 + gap;
    return *Domain::Polygonal(
        {Polygon{{Ring{{0, 0}, {1, 0}, {1, 0.3}, {0.55, 0.3}, {0.5, 0.9}, {0.45, 0.3}, {0, 0.3}}}},
         Polygon{{Ring{{0.4, y}, {0.6, y}, {0.6, y + 0.1}, {0.4, y + 0.1}}}}});
  };
  const Domain near = spike_and_block(0.02);
  EXPECT_TRUE(Forced(near, *SizingFunction::Uniform(0.01)->BindTo(near)).empty());
  const Domain far = spike_and_block(0.2);
  const std::vector<SharpCorner> corners = Forced(far, *SizingFunction::Uniform(0.01)->BindTo(far));
  ASSERT_EQ(corners.size(), 1u);
  EXPECT_EQ(corners[0].at, (Point2{0.5, 0.9}));
}

}  // namespace
}  // namespace disktune

// The boundary sub-segments beside which no valid packing has a non-obtuse mesh
// (forced_subsegments.h).
#include "server/engine/nonobtuse/forced_subsegments.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "server/engine/base/random.h"
#include "server/engine/geometry/tolerance.h"
#include "server/engine/sampling/boundary_sampling.h"
#include "tests/engine/packing_test_util.h"

namespace disktune {
namespace {

SizingFunction Radial(const Domain& domain) {
  // issue 11's radial cases (nonobtuse_figures)
  return *SizingFunction::Radial({0.5, 0.5}, 0.005, 0.05, 0.005, 0.02)->BindTo(domain);
}

// The annulus's plain boundary sampling with radial sizing, seed 8, leaves a 2.36 r sub-segment
// on the notch's lower edge beside its reflex tip (the upper edge's disks cover its middle): the
// one forced sub-segment. Its witness is checked here by brute force: no pinned disk covers it,
// and no valid centre within r_max of it lies across the sub-segment's line.
TEST(ForcedSubsegmentsTest, TheNotchTipsLongSubsegmentWithRadialSizing) {
  const Domain domain = FromWktFile("annulus_notch.wkt");
  const SizingFunction sizing = Radial(domain);
  const Packing packing = *SampleBoundaryConformingPacking(domain, sizing, 8);
  const std::vector<ForcedSubsegment> forced = SubsegmentsForcingObtuse(packing);
  ASSERT_EQ(forced.size(), 1u);
  const ForcedSubsegment& s = forced[0];
  const Point2 a = packing.center(s.a), b = packing.center(s.b);
  ASSERT_TRUE(packing.pinned(s.a) && packing.pinned(s.b));
  const Point2 tip{0.8, 0.5};  // the notch's reflex tip
  EXPECT_TRUE(a == tip || b == tip);
  const double r_max = sizing.max_radius();
  EXPECT_NEAR(s.length_radii, Distance(a, b) / r_max, 1e-12);
  EXPECT_GT(s.length_radii, 2.3);
  const Point2 m{(a.x + b.x) / 2, (a.y + b.y) / 2};
  EXPECT_LT(Distance(s.witness, m), Distance(a, b) / 2 - r_max);
  EXPECT_TRUE(domain.Contains(s.witness));
  for (int32_t j = 0; j < packing.size(); ++j) {
    if (packing.pinned(j)) {
      EXPECT_GT(Distance(s.witness, packing.center(j)), packing.radius(j));
    }
  }
  // Across the line, every point within r_max of the witness is outside D or in conflict with a
  // pinned disk.
  const Vector2 u = b - a;
  const double witness_side = Cross(u, s.witness - a);
  SplitMix64 random(1);
  int across = 0;
  for (int k = 0; k < 200000; ++k) {
    const double t = 2 * std::numbers::pi * random.Uniform();
    const double rho = r_max * std::sqrt(random.Uniform());
    const Point2 x{s.witness.x + rho * std::cos(t), s.witness.y + rho * std::sin(t)};
    if (Cross(u, x - a) * witness_side >= 0 || !domain.Contains(x)) continue;
    ++across;
    bool conflict = false;
    for (int32_t j = 0; j < packing.size() && !conflict; ++j) {
      conflict = packing.pinned(j) &&
                 Distance(x, packing.center(j)) < std::min(sizing.Radius(x), packing.radius(j));
    }
    ASSERT_TRUE(conflict) << "a valid centre across at (" << x.x << ", " << x.y << ")";
  }
  EXPECT_GT(across, 1000);  // the far side's part of D (beyond the notch's upper edge) was met
}

// Where tuning reaches a non-obtuse mesh (nonobtuse_figures: every L-shape run, the annulus's
// uniform runs and its radial runs but seed 8), no sub-segment may be certified: a certificate
// there would be false. The torus has none.
TEST(ForcedSubsegmentsTest, NoneWhereTuningReachesNonObtuse) {
  for (const std::string name : {"l_shape_holes.wkt", "annulus_notch.wkt"}) {
    const Domain domain = FromWktFile(name);
    for (const bool radial : {false, true}) {
      const SizingFunction sizing =
          radial ? Radial(domain) : *SizingFunction::Uniform(0.01)->BindTo(domain);
      for (uint64_t seed = 1; seed <= 10; ++seed) {
        if (name == "annulus_notch.wkt" && radial && seed == 8) continue;
        SCOPED_TRACE(name + (radial ? " radial" : " uniform") + " seed " + std::to_string(seed));
        const Packing packing = *SampleBoundaryConformingPacking(domain, sizing, seed);
        EXPECT_TRUE(SubsegmentsForcingObtuse(packing).empty());
      }
    }
  }
  EXPECT_TRUE(SubsegmentsForcingObtuse(Mps(Torus(), 0.01, 1)).empty());
}

}  // namespace
}  // namespace disktune

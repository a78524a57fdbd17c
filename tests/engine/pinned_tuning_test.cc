// Boundary-conforming packings under tuning: no phase and no tuner run ever moves or removes a
// pinned disk, and every state stays conflict-free and maximal.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include "server/engine/sampling/boundary_sampling.h"
#include "server/engine/tuning/density_tuner.h"
#include "server/engine/tuning/tuning_phase.h"
#include "tests/engine/packing_test_util.h"

namespace disktune {
namespace {

Packing Conforming(const Domain& domain, const SizingFunction& sizing, uint64_t seed) {
  auto packing = SampleBoundaryConformingPacking(domain, sizing, seed);
  EXPECT_TRUE(packing.ok()) << packing.status();
  return *std::move(packing);
}

// Each phase alone, attempt by attempt: pinned disks exactly in place, invariants after each
// change.
TEST(PinnedTuningTest, NoPhaseMovesOrRemovesAPinnedDisk) {
  struct Case {
    const char* shape;
    bool radial;
  };
  for (const Case& c : {Case{"l_shape_holes.wkt", false}, Case{"comb.wkt", false},
                        Case{"annulus_notch.wkt", true}}) {
    const Domain domain = FromWktFile(c.shape);
    const SizingFunction sizing =
        c.radial ? *SizingFunction::Radial({0.5, 0.5}, 0.02, 0.1, 0.02, 0.04)->BindTo(domain)
                 : *SizingFunction::Uniform(0.03)->BindTo(domain);
    for (const TuningPhase phase :
         {TuningPhase::kInjectVoidDiameter, TuningPhase::kInjectNeighborRepeller,
          TuningPhase::kInjectCrystalGrowth, TuningPhase::kEjectVoidDiameter,
          TuningPhase::kEjectNeighborAttractor, TuningPhase::kEjectCrystalGrowth}) {
      Packing packing = Conforming(domain, sizing, 7);
      const std::vector<Point2> pinned = SortedPinned(packing);
      ASSERT_FALSE(pinned.empty());
      auto op = MakePhaseOperation(phase, packing);
      if (!op.ok()) {
        // Phases for uniform radii only refuse a variable sizing up front.
        EXPECT_TRUE(c.radial) << PhaseName(phase) << ": " << op.status();
        continue;
      }
      TuningRng rng(11);
      const std::string where = std::string(c.shape) + " " + std::string(PhaseName(phase));
      int applied = 0;
      for (int attempt = 0; attempt < 300; ++attempt) {
        const PhaseAttempt outcome = (*op)->Attempt(packing, rng);
        if (!outcome.applied) continue;
        ++applied;
        ASSERT_EQ(SortedPinned(packing), pinned) << where << " attempt " << attempt;
        ExpectValid(packing, where + " attempt " + std::to_string(attempt));
      }
      EXPECT_GT(applied, 0) << where;
      EXPECT_EQ(packing.pinned_count(), static_cast<int64_t>(pinned.size())) << where;
    }
  }
}

// The automatic tuner up to 0.70 and down to 0.40, checked after every slice of a millisecond.
// The pinned boundary disks, about 1.3 r apart, keep a dense band along the boundary: the
// sparsest state reachable rises with the boundary's share of the disks (L-shape at r = 0.02:
// 0.424 with 213 of 756 disks pinned, against 0.358 unpinned), so the radii here are small enough
// for 0.40 (saturation measured at 0.370 and 0.371).
TEST(PinnedTuningTest, DensityTunerKeepsPinnedDisks) {
  struct Case {
    const char* shape;
    double r;
  };
  for (const Case& c : {Case{"l_shape_holes.wkt", 0.01}, Case{"multipolygon.wkt", 0.007}}) {
    const char* shape = c.shape;
    const Domain domain = FromWktFile(shape);
    const SizingFunction sizing = *SizingFunction::Uniform(c.r)->BindTo(domain);
    for (const double target : {0.70, 0.40}) {
      Packing packing = Conforming(domain, sizing, 3);
      const std::vector<Point2> pinned = SortedPinned(packing);
      TuningOptions options;
      options.target_density = target;
      options.seed = 5;
      auto tuner = DensityTuner::Create(packing, options);
      ASSERT_TRUE(tuner.ok()) << tuner.status();
      const std::string where = std::string(shape) + " to " + std::to_string(target);
      std::optional<TuningResult> result;
      int slices = 0;
      while (!result) {
        result = tuner->Run(packing, RunControl(),
                            RunControl::Clock::now() + std::chrono::milliseconds(1));
        ++slices;
        ASSERT_EQ(SortedPinned(packing), pinned) << where << " slice " << slices;
        ExpectValid(packing, where + " slice " + std::to_string(slices));
      }
      EXPECT_EQ(result->stop, TuningStop::kTargetReached)
          << where << ": " << TuningStopName(result->stop) << " at " << packing.density();
      EXPECT_LE(std::abs(packing.density() - target), tuner->tolerance()) << where;
    }
  }
}

}  // namespace
}  // namespace disktune

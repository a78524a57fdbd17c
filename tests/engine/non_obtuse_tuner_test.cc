// Non-obtuse tuning (paper section 6.1): every operation leaves the packing conflict-free and
// maximal with pinned disks in place, the live mesh stays the Delaunay mesh of the centres, and
// the tuner ends with no obtuse triangle or says which are left and why.
#include "server/engine/nonobtuse/non_obtuse_tuner.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "server/engine/analysis/spectral_analysis.h"
#include "server/engine/geometry/obtuse.h"
#include "server/engine/mesh/delaunay_mesh.h"
#include "server/engine/mesh/mesh_quality.h"
#include "server/engine/nonobtuse/live_triangulation.h"
#include "server/engine/nonobtuse/obtuse_repair.h"
#include "server/engine/sampling/boundary_sampling.h"
#include "tests/engine/packing_test_util.h"

namespace disktune {
namespace {

int64_t LiveObtuse(const Packing& packing, const LiveTriangulation& mesh) {
  int64_t count = 0;
  mesh.ForEachFace(packing, [&](const MeshFace& f) { count += ObtuseCorner(f) >= 0 ? 1 : 0; });
  return count;
}

int64_t MeshObtuse(const Packing& packing) {
  const auto mesh = DelaunayMesh(packing);
  EXPECT_TRUE(mesh.ok()) << mesh.status();
  const auto quality = ComputeMeshQuality(*mesh);
  EXPECT_TRUE(quality.ok()) << quality.status();
  return quality->obtuse_count;
}

struct Case {
  std::string name;
  Packing packing;
};

std::vector<Case> Cases(uint64_t seed) {
  std::vector<Case> cases;
  cases.push_back({"torus r = 0.025", Mps(Torus(), 0.025, seed)});
  cases.push_back({"radial torus", RadialTorusMps(seed)});
  const Domain l_shape = FromWktFile("l_shape_holes.wkt");
  cases.push_back({"l_shape_holes r = 0.03",
                   *SampleBoundaryConformingPacking(
                       l_shape, *SizingFunction::Uniform(0.03)->BindTo(l_shape), seed)});
  const Domain annulus = FromWktFile("annulus_notch.wkt");
  cases.push_back(
      {"annulus_notch radial",
       *SampleBoundaryConformingPacking(
           annulus, *SizingFunction::Radial({0.5, 0.5}, 0.02, 0.1, 0.02, 0.04)->BindTo(annulus),
           seed)});
  return cases;
}

// Each operation alone: conflict-free and maximal after every kept one, pinned disks in place,
// and the live mesh's obtuse count that of the mesh built from scratch.
TEST(ObtuseRepairTest, EveryOperationKeepsTheInvariantsAndTheLiveMesh) {
  for (const uint64_t seed : {1u, 2u}) {
    for (Case& c : Cases(seed)) {
      SCOPED_TRACE(c.name + ", seed " + std::to_string(seed));
      Packing& packing = c.packing;
      const std::vector<Point2> pinned = SortedPinned(packing);
      auto mesh = LiveTriangulation::Build(packing);
      ASSERT_TRUE(mesh.ok()) << mesh.status();
      auto repair = ObtuseRepair::Create(packing);
      ASSERT_TRUE(repair.ok()) << repair.status();
      TuningRng rng(seed);
      const int64_t before = LiveObtuse(packing, *mesh);
      ASSERT_EQ(before, MeshObtuse(packing));
      int kept = 0;
      for (int round = 0; round < 60; ++round) {
        std::vector<MeshFace> faces;
        mesh->ForEachFace(packing, [&](const MeshFace& f) {
          if (ObtuseCorner(f) >= 0) faces.push_back(f);
        });
        if (faces.empty()) break;
        const MeshFace face = faces[UniformIndex(rng, faces.size())];
        const RepairOutcome outcome =
            repair->Repair(packing, *mesh, face, ObtuseCorner(face), 1, rng);
        if (!outcome.attempt.applied) continue;
        ++kept;
        ExpectValid(packing, c.name + " after a repair");
        ASSERT_EQ(SortedPinned(packing), pinned);
      }
      EXPECT_GT(kept, 0);
      EXPECT_EQ(LiveObtuse(packing, *mesh), MeshObtuse(packing));
      EXPECT_LT(LiveObtuse(packing, *mesh), before);
    }
  }
}

// Issue 11's acceptance on the torus: no obtuse triangle left, uniform and variable sizing,
// every seed (local resampling and its kicks take the few that relocation, ejection and injection
// leave).
TEST(NonObtuseTunerTest, TorusEndsNonObtuse) {
  for (const uint64_t seed : {1u, 2u, 3u, 4u}) {
    for (const bool radial : {false, true}) {
      SCOPED_TRACE("seed " + std::to_string(seed) + (radial ? " radial" : " uniform"));
      Packing packing = radial ? RadialTorusMps(seed) : Mps(Torus(), 0.02, seed);
      const int64_t initial_count = packing.size();
      NonObtuseOptions options;
      options.seed = seed;
      auto tuner = NonObtuseTuner::Create(packing, options);
      ASSERT_TRUE(tuner.ok()) << tuner.status();
      auto result = tuner->RunToStop(packing, RunControl());
      ASSERT_TRUE(result.ok()) << result.status();
      ExpectValid(packing, "tuned");
      EXPECT_EQ(result->stop, NonObtuseStop::kNonObtuse) << result->reason;
      EXPECT_EQ(result->final_quality.obtuse_count, 0) << result->reason;
      EXPECT_EQ(MeshObtuse(packing), 0);
      EXPECT_TRUE(result->obtuse_left.empty());
      EXPECT_TRUE(result->reason.empty()) << result->reason;
      // The vertex loss the issue allows (9 % uniform, 12 % variable); ours is about 2 %.
      EXPECT_GE(packing.size(), initial_count * (radial ? 0.88 : 0.91));
      // A maximal, conflict-free uniform packing has no Delaunay angle under 30 degrees.
      if (!radial) {
        EXPECT_GE(result->final_quality.min_angle_deg, 30 - 1e-6);
      }
      EXPECT_EQ(result->progress.disk_count, packing.size());
      // Relocation does most of the work.
      EXPECT_GT(
          result->progress.relocations,
          result->progress.ejections + result->progress.injections + result->progress.resamplings);
    }
  }
}

double LowPower(const Packing& packing) {
  const int m = static_cast<int>(std::ceil(0.6 * std::sqrt(static_cast<double>(packing.size()))));
  const auto spectrum = RadialPeriodogram(packing, m);
  EXPECT_TRUE(spectrum.ok()) << spectrum.status();
  return spectrum.ok() ? LowFrequencyPower(*spectrum) : 1e9;
}

// Issue 11's randomness point: on the torus the tuned packing's low-frequency power is no higher
// than the MPS's. The repairs alone raise it (their ejections thin the packing at random spots);
// the Lloyd pass after them brings it below, and keeps the mesh non-obtuse and the packing valid.
TEST(NonObtuseTunerTest, TorusLowFrequencyPowerNoHigherThanTheMps) {
  for (const uint64_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const Packing mps = Mps(Torus(), 0.012, seed);
    const double mps_power = LowPower(mps);
    Packing packing = mps;
    NonObtuseOptions options;
    options.seed = seed;
    auto tuner = NonObtuseTuner::Create(packing, options);
    ASSERT_TRUE(tuner.ok()) << tuner.status();
    auto result = tuner->RunToStop(packing, RunControl());
    ASSERT_TRUE(result.ok()) << result.status();
    ExpectValid(packing, "tuned");
    EXPECT_EQ(MeshObtuse(packing), 0);
    EXPECT_GT(result->progress.relaxations, packing.size() / 4);
    EXPECT_LE(LowPower(packing), mps_power);
    EXPECT_GE(result->final_quality.min_angle_deg, 30 - 1e-6);
  }
  NonObtuseOptions negative;
  negative.relax_passes = -1;
  EXPECT_EQ(NonObtuseTuner::Create(Mps(Torus(), 0.03, 1), negative).status().code(),
            absl::StatusCode::kInvalidArgument);
}

// Tunes a boundary-conforming packing to a stop with `seed`; checks the final state valid and
// the pinned disks where they were. Nothing when the tuner fails (the failure is reported).
std::optional<NonObtuseResult> TuneToStopKeepingPins(Packing& packing, uint64_t seed) {
  const std::vector<Point2> pinned = SortedPinned(packing);
  NonObtuseOptions options;
  options.seed = seed;
  auto tuner = NonObtuseTuner::Create(packing, options);
  EXPECT_TRUE(tuner.ok()) << tuner.status();
  if (!tuner.ok()) return std::nullopt;
  auto result = tuner->RunToStop(packing, RunControl());
  EXPECT_TRUE(result.ok()) << result.status();
  if (!result.ok()) return std::nullopt;
  ExpectValid(packing, "tuned");
  EXPECT_EQ(SortedPinned(packing), pinned);
  return *std::move(result);
}

// With the boundary's sub-segments at most sqrt(2) r, the L-shape with holes (right-angled
// corners only) ends with no obtuse triangle, uniform and radial, theta_min >= 30 when uniform.
TEST(NonObtuseTunerTest, LShapeWithShortSubsegmentsEndsNonObtuse) {
  const Domain domain = FromWktFile("l_shape_holes.wkt");
  for (const uint64_t seed : {1u, 2u}) {
    for (const bool radial : {false, true}) {
      SCOPED_TRACE("seed " + std::to_string(seed) + (radial ? " radial" : " uniform"));
      const SizingFunction sizing =
          radial ? *SizingFunction::Radial({0.5, 0.5}, 0.01, 0.05, 0.01, 0.03)->BindTo(domain)
                 : *SizingFunction::Uniform(0.02)->BindTo(domain);
      Packing packing = *SampleBoundaryConformingPacking(domain, sizing, seed, {}, {},
                                                         {.max_subsegment_radii = 1.41421356});
      const std::optional<NonObtuseResult> result = TuneToStopKeepingPins(packing, seed);
      ASSERT_TRUE(result.has_value());
      EXPECT_EQ(result->stop, NonObtuseStop::kNonObtuse) << result->reason;
      EXPECT_EQ(MeshObtuse(packing), 0);
      if (!radial) {
        EXPECT_GE(result->final_quality.min_angle_deg, 30 - 1e-6);
      }
    }
  }
}

// With the plain boundary sampling (sub-segments up to 2 r) the repairs must place disks in the
// narrow bands beside long sub-segments and around pinned disks with too few interior
// neighbours: the seeded redraws do, judged after their new disks' relocations (issue 11's
// l_shape_holes cases, r = 0.01 and radial sizing, nonobtuse_figures' seeds). Before the seeded
// redraws 5 of the 10 uniform seeds ended non-obtuse, with them 8; with the relocations all 10,
// and all 10 radial ones (7 before).
TEST(NonObtuseTunerTest, LShapePlainBoundaryEverySeedEndsNonObtuse) {
  const Domain domain = FromWktFile("l_shape_holes.wkt");
  const SizingFunction uniform = *SizingFunction::Uniform(0.01)->BindTo(domain);
  const SizingFunction radial =
      *SizingFunction::Radial({0.5, 0.5}, 0.005, 0.05, 0.005, 0.02)->BindTo(domain);
  for (const SizingFunction* sizing : {&uniform, &radial}) {
    for (uint64_t seed = 1; seed <= 10; ++seed) {
      SCOPED_TRACE(std::string(sizing == &uniform ? "uniform" : "radial") + " seed " +
                   std::to_string(seed));
      Packing packing = *SampleBoundaryConformingPacking(domain, *sizing, seed);
      const std::optional<NonObtuseResult> result = TuneToStopKeepingPins(packing, seed);
      ASSERT_TRUE(result.has_value());
      EXPECT_TRUE(result->sharp_corners.empty());
      if (sizing == &uniform) {
        EXPECT_GE(result->final_quality.min_angle_deg, 30 - 1e-6);
      }
      EXPECT_EQ(MeshObtuse(packing), 0);
      EXPECT_EQ(result->final_quality.obtuse_count, 0);
      EXPECT_EQ(result->stop, NonObtuseStop::kNonObtuse);
    }
  }
}

// The annulus with a notch: a hole of 64 sub-segments 1.96 r long between pinned vertices (each
// needs its apex in a band 0.2 r deep) and a notch whose mouth corners are 98 degrees. Seeds 3
// and 4 kept 2 and 1 obtuse triangles (a pinned disk on a straight edge with one interior
// neighbour, an apex inside a sub-segment's circle) before the seeded redraws were judged after
// their relocations; now none.
TEST(NonObtuseTunerTest, AnnulusNotchPlainBoundaryEndsNonObtuse) {
  const Domain domain = FromWktFile("annulus_notch.wkt");
  const SizingFunction sizing = *SizingFunction::Uniform(0.01)->BindTo(domain);
  for (const uint64_t seed : {3u, 4u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    Packing packing = *SampleBoundaryConformingPacking(domain, sizing, seed);
    const std::optional<NonObtuseResult> result = TuneToStopKeepingPins(packing, seed);
    ASSERT_TRUE(result.has_value());
    EXPECT_TRUE(result->sharp_corners.empty());
    EXPECT_GE(result->final_quality.min_angle_deg, 30 - 1e-6);
    EXPECT_EQ(MeshObtuse(packing), 0);
    EXPECT_EQ(result->stop, NonObtuseStop::kNonObtuse);
  }
}

// The annulus's radial run with seed 8 keeps one obtuse triangle, on the notch's 2.36 r
// sub-segment beside its reflex tip: forced by its pinned disks (forced_subsegments.h), and the
// stop reason says so.
TEST(NonObtuseTunerTest, AnnulusNotchForcedSubsegmentIsExplained) {
  const Domain domain = FromWktFile("annulus_notch.wkt");
  const SizingFunction sizing =
      *SizingFunction::Radial({0.5, 0.5}, 0.005, 0.05, 0.005, 0.02)->BindTo(domain);
  Packing packing = *SampleBoundaryConformingPacking(domain, sizing, 8);
  const std::optional<NonObtuseResult> result = TuneToStopKeepingPins(packing, 8);
  ASSERT_TRUE(result.has_value());
  EXPECT_EQ(result->stop, NonObtuseStop::kObtuseLeft);
  ASSERT_EQ(result->forced_subsegments.size(), 1u);
  const ForcedSubsegment& forced = result->forced_subsegments[0];
  // Every triangle left faces it (the one the pins force), with its obtuse angle at the apex.
  ASSERT_FALSE(result->obtuse_left.empty());
  for (const ObtuseTriangle& t : result->obtuse_left) {
    const int on = static_cast<int>(std::count(t.vertex.begin(), t.vertex.end(), forced.a) +
                                    std::count(t.vertex.begin(), t.vertex.end(), forced.b));
    EXPECT_EQ(on, 2);
  }
  EXPECT_EQ(MeshObtuse(packing), static_cast<int64_t>(result->obtuse_left.size()));
  EXPECT_NE(result->reason.find("faces a boundary sub-segment longer than any disk spans"),
            std::string::npos)
      << result->reason;
}

// The same packing and seed tune to the same disks whatever ran before in the process (no
// state outlives a tuner: a server tunes many sessions).
TEST(NonObtuseTunerTest, DeterministicWhateverRanBefore) {
  const Domain domain = FromWktFile("l_shape_holes.wkt");
  const SizingFunction radial =
      *SizingFunction::Radial({0.5, 0.5}, 0.005, 0.05, 0.005, 0.02)->BindTo(domain);
  const SizingFunction uniform = *SizingFunction::Uniform(0.01)->BindTo(domain);
  const auto tuned = [&](const SizingFunction& sizing, std::vector<Point2>* created) {
    Packing packing = *SampleBoundaryConformingPacking(domain, sizing, 1);
    if (created != nullptr) *created = packing.centers();
    NonObtuseOptions options;
    options.seed = 1;
    auto tuner = NonObtuseTuner::Create(packing, options);
    EXPECT_TRUE(tuner.ok()) << tuner.status();
    EXPECT_TRUE(tuner->RunToStop(packing, RunControl()).ok());
    return packing.centers();
  };
  std::vector<Point2> created_first, created_again;
  const std::vector<Point2> first = tuned(radial, &created_first);
  tuned(uniform, nullptr);
  const std::vector<Point2> again = tuned(radial, &created_again);
  EXPECT_EQ(created_first, created_again);
  EXPECT_EQ(first, again);
}

TEST(NonObtuseTunerTest, PinnedDisksStayAndForcedTrianglesAreExplained) {
  // The comb's teeth end in 8-degree corners whose first pinned disks on either side form an
  // obtuse triangle no tuning may change.
  const Domain comb = FromWktFile("comb.wkt");
  Packing packing =
      *SampleBoundaryConformingPacking(comb, *SizingFunction::Uniform(0.02)->BindTo(comb), 4);
  const std::vector<Point2> pinned = SortedPinned(packing);
  auto tuner = NonObtuseTuner::Create(packing, {});
  ASSERT_TRUE(tuner.ok()) << tuner.status();
  auto result = tuner->RunToStop(packing, RunControl());
  ASSERT_TRUE(result.ok()) << result.status();
  ExpectValid(packing, "tuned comb");
  EXPECT_EQ(SortedPinned(packing), pinned);
  EXPECT_LT(result->final_quality.obtuse_count, result->initial_quality.obtuse_count);
  ASSERT_EQ(result->stop, NonObtuseStop::kObtuseLeft);
  EXPECT_FALSE(result->obtuse_left.empty());
  // The five tips are sharper than the 30 degrees every non-obtuse triangle of equal disks has:
  // as the bound says, an obtuse triangle is left at each of them.
  ASSERT_EQ(result->sharp_corners.size(), 5u);
  for (const SharpCorner& corner : result->sharp_corners) {
    EXPECT_TRUE(std::any_of(result->obtuse_left.begin(), result->obtuse_left.end(),
                            [&](const ObtuseTriangle& t) {
                              return std::find(t.corner.begin(), t.corner.end(), corner.at) !=
                                     t.corner.end();
                            }))
        << corner.at.x << " " << corner.at.y;
  }
  EXPECT_NE(result->reason.find("5 polygon corners sharper than any non-obtuse mesh allows"),
            std::string::npos)
      << result->reason;
}

TEST(NonObtuseTunerTest, BudgetsAndCancellationLeaveAValidPacking) {
  Packing packing = Mps(Torus(), 0.03, 5);
  NonObtuseOptions options;
  options.max_attempts = 5;
  auto tuner = NonObtuseTuner::Create(packing, options);
  ASSERT_TRUE(tuner.ok()) << tuner.status();
  auto result = tuner->RunToStop(packing, RunControl());
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->stop, NonObtuseStop::kBudgetExhausted);
  EXPECT_EQ(result->progress.attempts, 5);
  ExpectValid(packing, "after the budget");

  std::atomic<bool> cancelled{true};
  auto again = NonObtuseTuner::Create(packing, {});
  ASSERT_TRUE(again.ok()) << again.status();
  const RunControl control(RunControl::Clock::time_point::max(), &cancelled);
  auto stopped = again->RunToStop(packing, control);
  ASSERT_TRUE(stopped.ok()) << stopped.status();
  EXPECT_EQ(stopped->stop, NonObtuseStop::kCancelled);
  ExpectValid(packing, "after the cancel");
}

TEST(NonObtuseTunerTest, RefusesPolygonsWithoutPinnedDisksAndBadBudgets) {
  const Domain l_shape = FromWktFile("l_shape_holes.wkt");
  const Packing plain = Mps(l_shape, 0.03, 1);
  const auto refused = NonObtuseTuner::Create(plain, {});
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(refused.status().message().find("boundary-conforming"), std::string::npos);
  NonObtuseOptions negative;
  negative.max_changes = -1;
  EXPECT_EQ(NonObtuseTuner::Create(Mps(Torus(), 0.03, 1), negative).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace disktune

// One driver for every tuning phase (issue 10): each phase runs on every domain of tests/data and
// on the torus, with uniform and radial sizing, over three seeds, and after every single attempt
// the packing is checked against guide section 4 (the verifier: conflict-free and maximal) and
// the attempt's own bookkeeping (disk count, the direction of the density, an attempt that
// reports no change leaves the packing exactly as it was; pinned disks are never moved).
#include <gtest/gtest.h>

#include <algorithm>
#include <ostream>
#include <string>
#include <tuple>
#include <vector>

#include "server/engine/sampling/boundary_sampling.h"
#include "server/engine/tuning/tuning_phase.h"
#include "tests/engine/packing_test_util.h"

namespace disktune {
namespace {

enum class Sizing { kUniform, kRadial, kConforming };

struct PhaseCase {
  TuningPhase phase;
  std::string domain;  // "torus" or a file of tests/data
  Sizing sizing;
};

// For ctest's names: the case, not its bytes.
void PrintTo(const PhaseCase& c, std::ostream* os) {
  *os << PhaseName(c.phase) << " on " << c.domain;
}

std::string Name(const ::testing::TestParamInfo<PhaseCase>& info) {
  std::string domain = info.param.domain;
  for (char& c : domain) c = (c == '.' ? '_' : c);
  const char* sizing = info.param.sizing == Sizing::kUniform  ? "uniform"
                       : info.param.sizing == Sizing::kRadial ? "radial"
                                                              : "conforming";
  return std::string(PhaseName(info.param.phase)) + "_" + domain + "_" + sizing;
}

// An MPS start: r = 0.04 (about 450 disks on the unit torus), radial sizing from 0.03 at the
// centre to 0.06, or uniform and boundary-conforming (pinned boundary disks).
Packing Start(const PhaseCase& c, uint64_t seed) {
  const Domain domain = c.domain == "torus" ? Torus() : FromWktFile(c.domain);
  if (c.sizing == Sizing::kRadial) {
    const SizingFunction sizing =
        *SizingFunction::Radial({0.5, 0.5}, 0.03, 0.3, 0.03, 0.06)->BindTo(domain);
    return *SampleMaximalPoissonDisks(domain, sizing, seed);
  }
  const SizingFunction sizing = *SizingFunction::Uniform(0.04)->BindTo(domain);
  if (c.sizing == Sizing::kConforming) {
    return *SampleBoundaryConformingPacking(domain, sizing, seed);
  }
  return *SampleMaximalPoissonDisks(domain, sizing, seed);
}

class PhaseInvariantsTest : public ::testing::TestWithParam<PhaseCase> {};

TEST_P(PhaseInvariantsTest, EveryAttemptLeavesAConflictFreeMaximalPacking) {
  const PhaseCase& c = GetParam();
  constexpr int kAttempts = 60;
  int64_t changes = 0;
  for (const uint64_t seed : {1, 2, 3}) {
    Packing packing = Start(c, seed);
    ExpectValid(packing, "the start");
    auto operation = MakePhaseOperation(c.phase, packing);
    if (!operation.ok()) {
      // Phases that do not suit the packing (variable radii for crystal growth and the
      // repeller) say so instead of running.
      EXPECT_TRUE(operation.status().code() == absl::StatusCode::kFailedPrecondition ||
                  operation.status().code() == absl::StatusCode::kUnimplemented)
          << operation.status();
      GTEST_SKIP() << operation.status();
    }
    std::vector<Point2> pinned;
    for (int32_t i = 0; i < packing.size(); ++i) {
      if (packing.pinned(i)) pinned.push_back(packing.center(i));
    }
    TuningRng rng(seed);
    for (int k = 0; k < kAttempts; ++k) {
      const std::vector<Point2> before = packing.centers();
      const double density = packing.density();
      const PhaseAttempt a = (*operation)->Attempt(packing, rng);
      const std::string where =
          Name({c, 0}) + " seed " + std::to_string(seed) + " attempt " + std::to_string(k);
      ASSERT_EQ(packing.size(), static_cast<int64_t>(before.size()) + a.injected - a.ejected)
          << where;
      if (!a.applied) {
        ASSERT_EQ(a.changes(), 0) << where;
        ASSERT_EQ(packing.centers(), before) << where;
      }
      // Crystal growth may lose disks on the way (those in conflict with a disk pulled to an
      // attractor go before the void is filled again); the other phases move one way only.
      const bool crystal = c.phase == TuningPhase::kInjectCrystalGrowth ||
                           c.phase == TuningPhase::kEjectCrystalGrowth;
      if (!crystal && Injects(c.phase)) {
        ASSERT_GE(packing.density(), density - 1e-12) << where;
      } else if (!crystal) {
        ASSERT_LE(packing.density(), density + 1e-12) << where;
      }
      ExpectValid(packing, where);
      if (::testing::Test::HasFatalFailure()) return;
      changes += a.changes();
    }
    // Pinned disks keep their exact places.
    std::vector<Point2> still;
    for (int32_t i = 0; i < packing.size(); ++i) {
      if (packing.pinned(i)) still.push_back(packing.center(i));
    }
    std::sort(pinned.begin(), pinned.end(),
              [](Point2 a, Point2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
    std::sort(still.begin(), still.end(),
              [](Point2 a, Point2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
    EXPECT_EQ(still, pinned);
  }
  EXPECT_GT(changes, 0) << "the phase never changed the packing";
}

std::vector<PhaseCase> AllCases() {
  std::vector<PhaseCase> cases;
  const std::vector<std::string> domains = {"torus", "l_shape_holes.wkt", "comb.wkt",
                                            "annulus_notch.wkt", "multipolygon.wkt"};
  for (const TuningPhase phase :
       {TuningPhase::kInjectVoidDiameter, TuningPhase::kInjectNeighborRepeller,
        TuningPhase::kInjectCrystalGrowth, TuningPhase::kEjectVoidDiameter,
        TuningPhase::kEjectNeighborAttractor, TuningPhase::kEjectCrystalGrowth}) {
    for (const std::string& domain : domains) {
      cases.push_back({phase, domain, Sizing::kUniform});
      cases.push_back({phase, domain, Sizing::kRadial});
      if (domain != "torus") cases.push_back({phase, domain, Sizing::kConforming});
    }
  }
  return cases;
}

INSTANTIATE_TEST_SUITE_P(AllPhases, PhaseInvariantsTest, ::testing::ValuesIn(AllCases()), Name);

}  // namespace
}  // namespace disktune

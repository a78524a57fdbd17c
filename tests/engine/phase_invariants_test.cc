// One driver for every tuning phase (issue 10): each phase runs on every domain of tests/data and
// on the torus, with uniform and variable sizing (radial, r_max / r_min = 2 and a steeper 4), over
// three seeds, and after every single attempt the packing is checked against guide section 4 (the
// verifier: conflict-free and maximal), against section 5's conflict rule (a moved or new centre
// lies in no earlier disk) and against the attempt's own bookkeeping (disk count, the direction
// of the density, an attempt that reports no change leaves the packing exactly as it was; pinned
// disks are never moved).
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

enum class Sizing { kUniform, kRadial, kRadialWide, kConforming };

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
  const char* sizing = info.param.sizing == Sizing::kUniform      ? "uniform"
                       : info.param.sizing == Sizing::kRadial     ? "radial"
                       : info.param.sizing == Sizing::kRadialWide ? "radial_wide"
                                                                  : "conforming";
  return std::string(PhaseName(info.param.phase)) + "_" + domain + "_" + sizing;
}

// An MPS start: r = 0.04 (about 450 disks on the unit torus), radial sizing from 0.03 at the
// centre to 0.06, radial from 0.015 to 0.06 at slope 0.5 (radii change by half their size across
// a disk), or uniform and boundary-conforming (pinned boundary disks).
Packing Start(const PhaseCase& c, uint64_t seed) {
  const Domain domain = c.domain == "torus" ? Torus() : FromWktFile(c.domain);
  if (c.sizing == Sizing::kRadial) {
    const SizingFunction sizing =
        *SizingFunction::Radial({0.5, 0.5}, 0.03, 0.3, 0.03, 0.06)->BindTo(domain);
    return *SampleMaximalPoissonDisks(domain, sizing, seed);
  }
  if (c.sizing == Sizing::kRadialWide) {
    const SizingFunction sizing =
        *SizingFunction::Radial({0.5, 0.5}, 0.015, 0.5, 0.015, 0.06)->BindTo(domain);
    return *SampleMaximalPoissonDisks(domain, sizing, seed);
  }
  const SizingFunction sizing = *SizingFunction::Uniform(0.04)->BindTo(domain);
  if (c.sizing == Sizing::kConforming) {
    return *SampleBoundaryConformingPacking(domain, sizing, seed);
  }
  return *SampleMaximalPoissonDisks(domain, sizing, seed);
}

// The conflict rule of paper section 5, beyond the pair rule the verifier checks: a moved or new
// centre lies in no disk that was there before (it arrives last), though it may cover their
// centres. The new and moved disks are those whose centre is not among `before`; among
// themselves the pair rule holds (they arrived in some order within the attempt).
void ExpectArrivalsOutsideEarlierDisks(const Packing& packing, const std::vector<Point2>& before,
                                       const std::string& where) {
  const auto less = [](Point2 a, Point2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); };
  std::vector<Point2> old = before;
  std::sort(old.begin(), old.end(), less);
  const auto was_there = [&](Point2 x) {
    const auto it = std::lower_bound(old.begin(), old.end(), x, less);
    return it != old.end() && it->x == x.x && it->y == x.y;
  };
  for (int32_t i = 0; i < packing.size(); ++i) {
    if (was_there(packing.center(i))) continue;
    packing.ForEachWithin(packing.center(i), packing.max_radius(), [&](int32_t j, Vector2 d) {
      if (j == i || !was_there(packing.center(j))) return;
      const double rj = packing.radius(j) * (1 - kEps);
      EXPECT_GE(SquaredLength(d), rj * rj)
          << where << ": the new centre of disk " << i << " lies inside the earlier disk " << j;
    });
  }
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
    const bool crystal =
        c.phase == TuningPhase::kInjectCrystalGrowth || c.phase == TuningPhase::kEjectCrystalGrowth;
    if (!operation.ok()) {
      // Only crystal growth refuses variable radii (its crystal is a lattice of one side; paper
      // section 5 has two phases each way for them), and says so instead of running.
      EXPECT_TRUE(crystal && !packing.sizing().uniform()) << operation.status();
      EXPECT_EQ(operation.status().code(), absl::StatusCode::kFailedPrecondition)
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
      // attractor go before the void is filled again); the other phases move one way only, with
      // variable radii too (where a moved disk's radius changes).
      if (!crystal && Injects(c.phase)) {
        ASSERT_GE(packing.density(), density - 1e-12) << where;
      } else if (!crystal) {
        ASSERT_LE(packing.density(), density + 1e-12) << where;
      }
      ExpectValid(packing, where);
      ExpectArrivalsOutsideEarlierDisks(packing, before, where);
      if (::testing::Test::HasFatalFailure() || ::testing::Test::HasFailure()) return;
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
      cases.push_back({phase, domain, Sizing::kRadialWide});
      if (domain != "torus") cases.push_back({phase, domain, Sizing::kConforming});
    }
  }
  return cases;
}

INSTANTIATE_TEST_SUITE_P(AllPhases, PhaseInvariantsTest, ::testing::ValuesIn(AllCases()), Name);

}  // namespace
}  // namespace disktune

// Helpers shared by the engine tests: test domains, MPS starts, and the invariant check of guide
// section 4 that the tuning tests run after every attempt.
#ifndef DISKTUNE_TESTS_ENGINE_PACKING_TEST_UTIL_H_
#define DISKTUNE_TESTS_ENGINE_PACKING_TEST_UTIL_H_

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/packing/packing.h"
#include "server/engine/packing/packing_verifier.h"
#include "server/engine/phases/change_counts.h"
#include "server/engine/phases/tuning_random.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"

namespace disktune {

inline Domain Torus() { return *Domain::PeriodicSquare(1.0); }

// A shape of tests/data.
inline Domain FromWktFile(const std::string& name) {
  std::ifstream in(std::string(DISKTUNE_TEST_DATA_DIR) + "/" + name);
  std::stringstream text;
  text << in.rdbuf();
  auto domain = Domain::FromWkt(text.str());
  EXPECT_TRUE(domain.ok()) << name << ": " << domain.status();
  return *domain;
}

// An MPS of `domain` with uniform radius r.
inline Packing Mps(const Domain& domain, double r, uint64_t seed) {
  const SizingFunction sizing = *SizingFunction::Uniform(r)->BindTo(domain);
  auto packing = SampleMaximalPoissonDisks(domain, sizing, seed);
  EXPECT_TRUE(packing.ok()) << packing.status();
  return *std::move(packing);
}

// An MPS of the periodic square of side `side` with uniform radius r.
inline Packing TorusMps(double side, double r, uint64_t seed) {
  return Mps(*Domain::PeriodicSquare(side), r, seed);
}

// A variable sizing on the unit torus that every phase for variable radii is tested with: radius
// 0.015 at the centre, growing with slope 0.05 to 0.035.
inline SizingFunction RadialTorusSizing() {
  const auto sizing = SizingFunction::Radial({0.5, 0.5}, 0.015, 0.05, 0.015, 0.035);
  EXPECT_TRUE(sizing.ok()) << sizing.status();
  return *sizing->BindTo(Torus());
}

// An MPS of the unit torus with RadialTorusSizing().
inline Packing RadialTorusMps(uint64_t seed) {
  auto packing = SampleMaximalPoissonDisks(Torus(), RadialTorusSizing(), seed);
  EXPECT_TRUE(packing.ok()) << packing.status();
  return *std::move(packing);
}

// The pinned disks' centres, sorted: equal before and after a tuning that kept them in place.
inline std::vector<Point2> SortedPinned(const Packing& packing) {
  std::vector<Point2> out;
  for (int32_t i = 0; i < packing.size(); ++i) {
    if (packing.pinned(i)) out.push_back(packing.center(i));
  }
  std::sort(out.begin(), out.end(),
            [](Point2 a, Point2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  return out;
}

// Conflict-free and maximal by the verifier; `where` names the state in a failure.
inline void ExpectValid(const Packing& packing, const std::string& where) {
  const auto stats = VerifyPacking(packing);
  ASSERT_TRUE(stats.ok()) << stats.status();
  ASSERT_TRUE(stats->conflict_free) << where << ": min ratio " << stats->min_distance_ratio;
  ASSERT_TRUE(stats->maximal) << where << ": gap " << stats->max_gap_ratio << " at ("
                              << stats->max_gap_point.x << ", " << stats->max_gap_point.y << ")";
}

// One attempt as a phase test sees it: the attempt and the state before it.
struct CheckedAttempt {
  int k = 0;
  std::string where;  // "<name> seed <s> attempt <k>"
  int64_t size_before = 0;
  double density_before = 0;
  PhaseAttempt attempt;
};

struct AttemptTotals {
  int applied = 0;
  int64_t injected = 0;
  int64_t ejected = 0;
};

// The driver of every phase test: runs `attempts` attempts of `phase` with TuningRng(seed) and
// checks after each what holds for every phase (the disk count moves by injected - ejected, an
// attempt not applied changes nothing, and every `verify_every` attempts the invariants of guide
// section 4), then `check` (the phase's own assertions). Stops at the first fatal failure.
template <typename Phase, typename Check>
AttemptTotals RunAttemptsChecked(Phase& phase, Packing& packing, uint64_t seed, int attempts,
                                 int verify_every, const std::string& name, Check check) {
  TuningRng rng(seed);
  AttemptTotals totals;
  for (int k = 0; k < attempts; ++k) {
    CheckedAttempt a;
    a.k = k;
    a.where = name + " seed " + std::to_string(seed) + " attempt " + std::to_string(k);
    a.size_before = packing.size();
    a.density_before = packing.density();
    const std::vector<Point2> centers = packing.centers();
    a.attempt = phase.Attempt(packing, rng);
    const PhaseAttempt& p = a.attempt;
    EXPECT_GE(p.injected, 0) << a.where;
    EXPECT_GE(p.ejected, 0) << a.where;
    EXPECT_EQ(packing.size(), a.size_before + p.injected - p.ejected) << a.where;
    if (!p.applied) {
      EXPECT_EQ(p.changes(), 0) << a.where;
      EXPECT_EQ(packing.centers(), centers) << a.where << ": an attempt not applied moved disks";
    }
    check(a);
    if ((k + 1) % verify_every == 0 || k + 1 == attempts) ExpectValid(packing, a.where);
    if (::testing::Test::HasFailure()) return totals;
    totals.applied += p.applied ? 1 : 0;
    totals.injected += p.injected;
    totals.ejected += p.ejected;
  }
  return totals;
}

}  // namespace disktune

#endif  // DISKTUNE_TESTS_ENGINE_PACKING_TEST_UTIL_H_

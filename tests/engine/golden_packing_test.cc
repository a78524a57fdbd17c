// Golden checksums (issue 10): the disks after MPS, after 300 attempts of each phase and after the
// automatic tuner both ways, for three seeds on the torus and on a polygon with holes, fixed before
// the engine is moved into folders. A refactoring that keeps behaviour keeps every one of these; a
// deliberate change of behaviour updates them in its own commit, saying why.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <tuple>
#include <utility>

#include "server/engine/tuning/density_tuner.h"
#include "server/engine/tuning/tuning_phase.h"
#include "tests/engine/packing_test_util.h"

namespace disktune {
namespace {

// FNV-1a over the bits of every centre and radius, in packing order.
uint64_t Checksum(const Packing& packing) {
  uint64_t h = 0xcbf29ce484222325ULL;
  const auto mix = [&h](double v) {
    uint64_t bits = 0;
    std::memcpy(&bits, &v, sizeof bits);
    for (int k = 0; k < 8; ++k) {
      h ^= (bits >> (8 * k)) & 0xff;
      h *= 0x100000001b3ULL;
    }
  };
  for (int32_t i = 0; i < packing.size(); ++i) {
    mix(packing.center(i).x);
    mix(packing.center(i).y);
    mix(packing.radius(i));
  }
  return h;
}

struct Case {
  std::string domain;  // "torus" or a file of tests/data
  uint64_t seed;
};

Packing Start(const Case& c) {
  const Domain domain = c.domain == "torus" ? Torus() : FromWktFile(c.domain);
  return Mps(domain, 0.03, c.seed);
}

// Key: domain, seed, stage ("mps" or a phase name).
const std::map<std::tuple<std::string, uint64_t, std::string>, uint64_t>& Golden() {
  static const auto* const golden =
      new std::map<std::tuple<std::string, uint64_t, std::string>, uint64_t>{
#include "tests/engine/golden_packing_checksums.inc"
      };
  return *golden;
}

TEST(GoldenPackingTest, MpsAndEveryPhaseKeepTheirChecksums) {
  int checked = 0;
  std::string listing;  // the current values, printed on a mismatch for a deliberate update
  for (const std::string domain : {"torus", "l_shape_holes.wkt"}) {
    for (const uint64_t seed : {1, 2, 3}) {
      const Packing mps = Start({domain, seed});
      std::map<std::string, uint64_t> stages = {{"mps", Checksum(mps)}};
      for (const TuningPhase phase :
           {TuningPhase::kInjectVoidDiameter, TuningPhase::kInjectNeighborRepeller,
            TuningPhase::kInjectCrystalGrowth, TuningPhase::kEjectVoidDiameter,
            TuningPhase::kEjectNeighborAttractor, TuningPhase::kEjectCrystalGrowth}) {
        Packing packing = mps;
        auto operation = MakePhaseOperation(phase, packing);
        ASSERT_TRUE(operation.ok()) << operation.status();
        TuningRng rng(seed * 1000 + static_cast<uint64_t>(phase));
        for (int k = 0; k < 300; ++k) (*operation)->Attempt(packing, rng);
        ExpectValid(packing, domain + " " + std::string(PhaseName(phase)));
        stages[std::string(PhaseName(phase))] = Checksum(packing);
      }
      // The automatic policy both ways, tiling off at this size, within an attempt budget.
      for (const auto& [name, target] : {std::pair{"tune_up", 0.8}, std::pair{"tune_down", 0.33}}) {
        Packing packing = mps;
        TuningOptions options;
        options.target_density = target;
        options.seed = seed;
        options.max_attempts = 20000;
        auto tuner = DensityTuner::Create(packing, options);
        ASSERT_TRUE(tuner.ok()) << tuner.status();
        const TuningResult result = tuner->RunToStop(packing, RunControl());
        ExpectValid(packing, domain + " " + name);
        stages[name] = Checksum(packing) ^ static_cast<uint64_t>(result.progress.attempts);
      }
      for (const auto& [stage, sum] : stages) {
        char line[200];
        std::snprintf(line, sizeof line, "{{\"%s\", %llu, \"%s\"}, 0x%016llxULL},\n",
                      domain.c_str(), static_cast<unsigned long long>(seed), stage.c_str(),
                      static_cast<unsigned long long>(sum));
        listing += line;
        const auto it = Golden().find({domain, seed, stage});
        if (it == Golden().end()) {
          ADD_FAILURE() << "no golden value for " << domain << " " << seed << " " << stage;
          continue;
        }
        EXPECT_EQ(it->second, sum) << domain << " seed " << seed << " " << stage;
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, static_cast<int>(Golden().size()));
  if (HasFailure()) std::printf("current values:\n%s", listing.c_str());
}

}  // namespace
}  // namespace disktune

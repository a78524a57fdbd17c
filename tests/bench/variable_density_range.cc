// The range of density that the automatic tuner reaches for variable sizing (issue 11 item 4,
// paper section 5: two phases each way, no crystal growth): on the unit torus, for radial, linear
// and grid sizing with r_max / r_min of 2, 4 and 10 (r_max = 0.016), over several seeds, the MPS
// density, the densest state the tuner reaches towards 0.9069 and the sparsest towards 0.3023,
// each verified. Not a Google Benchmark: it prints a table.
//
// On the torus a linear gradient is not periodic (the sizing refuses it), so "linear" is the
// periodic tent r = r_min + (r_max - r_min)(1 - 2 |x - 0.5|), given as grid nodes: linear in x on
// each half of the square, constant in y. "grid" is a smooth field of sines on 8 x 8 nodes.
//
//   variable_density_range [--seeds S] [--kinds radial,linear,grid] [--ratios 2,4,10]
//   variable_density_range --issue-case   (radial 0.004..0.016, MPS seed 24, the CLI's tune seed)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "server/engine/base/random.h"
#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/packing/packing_verifier.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"
#include "server/engine/tuning/density_tuner.h"
#include "server/engine/tuning/tuning_phase.h"

namespace disktune {
namespace {

constexpr double kMaxRadius = 0.016;

struct Args {
  int seeds = 3;
  std::vector<std::string> kinds = {"radial", "linear", "grid"};
  std::vector<double> ratios = {2, 4, 10};
  bool issue_case = false;
};

std::vector<std::string> SplitList(const char* text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) out.push_back(item);
  return out;
}

// The sizing of one case on the unit torus, r in [kMaxRadius / ratio, kMaxRadius].
absl::StatusOr<SizingFunction> CaseSizing(const std::string& kind, double ratio,
                                          const Domain& torus) {
  const double r_min = kMaxRadius / ratio;
  if (kind == "radial") {
    // From r_min at the centre to r_max at distance 0.4 (the issue's case for ratio 4).
    auto f =
        SizingFunction::Radial({0.5, 0.5}, r_min, (kMaxRadius - r_min) / 0.4, r_min, kMaxRadius);
    if (!f.ok()) return f.status();
    return f->BindTo(torus);
  }
  constexpr int kNodes = 8;
  std::vector<double> values(kNodes * kNodes);
  for (int j = 0; j < kNodes; ++j) {
    for (int i = 0; i < kNodes; ++i) {
      const double x = static_cast<double>(i) / kNodes, y = static_cast<double>(j) / kNodes;
      double t;  // in [0, 1]
      if (kind == "linear") {
        t = 1 - 2 * std::abs(x - 0.5);  // r_min at x = 0, r_max at x = 0.5
      } else {
        t = 0.5 + 0.25 * std::sin(2 * std::numbers::pi * x) +
            0.25 * std::cos(2 * std::numbers::pi * (x + 2 * y));
      }
      values[j * kNodes + i] = r_min + (kMaxRadius - r_min) * t;
    }
  }
  auto f = SizingFunction::Grid(Box2{{0, 0}, {1, 1}}, kNodes, kNodes, std::move(values));
  if (!f.ok()) return f.status();
  return f->BindTo(torus);
}

struct Reached {
  double density = 0;
  bool valid = false;
  double seconds = 0;
  std::string stop;
};

// The automatic tuner towards `target` (or one phase alone, to its stall) from `packing`.
Reached Tune(Packing& packing, double target, uint64_t seed,
             std::optional<TuningPhase> phase = std::nullopt) {
  TuningOptions options;
  options.target_density = target;
  options.seed = seed;
  options.phase = phase;
  Reached out;
  auto tuner = DensityTuner::Create(packing, options);
  if (!tuner.ok()) {
    out.stop = std::string(tuner.status().message());
    return out;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const TuningResult result = tuner->RunToStop(packing, RunControl());
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out.density = packing.density();
  out.stop = std::string(TuningStopName(result.stop));
  const auto stats = VerifyPacking(packing);
  out.valid = stats.ok() && stats->conflict_free && stats->maximal;
  return out;
}

int Run(const Args& args) {
  const Domain torus = *Domain::PeriodicSquare(1);
  if (args.issue_case) {
    // As `disktune create --domain torus --side 1 --sizing radial:0.5,0.5,0.004,0.03,0.004,0.016
    // --seed 24` then `disktune tune NAME --target T`: the service's first tune seed.
    const SizingFunction sizing =
        *SizingFunction::Radial({0.5, 0.5}, 0.004, 0.03, 0.004, 0.016)->BindTo(torus);
    const Packing mps = *SampleMaximalPoissonDisks(torus, sizing, 24);
    const uint64_t tune_seed = SplitMix64Hash(SplitMix64Hash(24) ^ 0);
    std::printf("radial torus, MPS seed 24: %lld disks, density %.4f\n",
                static_cast<long long>(mps.size()), mps.density());
    for (const double target : {0.9, 0.3023}) {
      Packing packing = mps;
      const Reached r = Tune(packing, target, tune_seed);
      std::printf("  tune --target %.4f: %.4f (%s, %s, %.1f s)\n", target, r.density,
                  r.stop.c_str(), r.valid ? "verified" : "NOT VALID", r.seconds);
      // Each phase alone to its stall, the second from the first's saturated state.
      packing = mps;
      for (const TuningPhase phase :
           target > mps.density()
               ? std::vector{TuningPhase::kInjectVoidDiameter, TuningPhase::kInjectNeighborRepeller}
               : std::vector{TuningPhase::kEjectVoidDiameter,
                             TuningPhase::kEjectNeighborAttractor}) {
        const Reached alone = Tune(packing, target, tune_seed, phase);
        std::printf("    %s alone: %.4f (%s, %s, %.1f s)\n", std::string(PhaseName(phase)).c_str(),
                    alone.density, alone.stop.c_str(), alone.valid ? "verified" : "NOT VALID",
                    alone.seconds);
      }
    }
    return 0;
  }
  std::printf(
      "| sizing | r_max/r_min | seed | disks | MPS | densest | sec | sparsest | sec | valid |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  bool all_valid = true;
  for (const std::string& kind : args.kinds) {
    for (const double ratio : args.ratios) {
      const auto sizing = CaseSizing(kind, ratio, torus);
      if (!sizing.ok()) {
        std::fprintf(stderr, "%s %g: %s\n", kind.c_str(), ratio,
                     std::string(sizing.status().message()).c_str());
        return 1;
      }
      double lo = 1, hi = 0;
      for (int s = 1; s <= args.seeds; ++s) {
        const auto seed = static_cast<uint64_t>(s);
        const Packing mps = *SampleMaximalPoissonDisks(torus, *sizing, seed);
        Packing dense = mps, sparse = mps;
        const Reached up = Tune(dense, kDensestDensity, seed);
        const Reached down = Tune(sparse, kSparsestDensity, seed);
        const bool valid = up.valid && down.valid;
        all_valid = all_valid && valid;
        hi = std::max(hi, up.density);
        lo = std::min(lo, down.density);
        std::printf("| %s | %g | %d | %lld | %.4f | %.4f | %.1f | %.4f | %.1f | %s |\n",
                    kind.c_str(), ratio, s, static_cast<long long>(mps.size()), mps.density(),
                    up.density, up.seconds, down.density, down.seconds, valid ? "yes" : "NO");
        std::fflush(stdout);
      }
      std::printf("| %s | %g | range | | | **%.4f** | | **%.4f** | | |\n", kind.c_str(), ratio, hi,
                  lo);
    }
  }
  return all_valid ? 0 : 1;
}

}  // namespace
}  // namespace disktune

int main(int argc, char** argv) {
  disktune::Args args;
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (!std::strcmp(argv[i], "--seeds") && has_value) {
      args.seeds = std::atoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--kinds") && has_value) {
      args.kinds = disktune::SplitList(argv[++i]);
    } else if (!std::strcmp(argv[i], "--ratios") && has_value) {
      args.ratios.clear();
      for (const std::string& r : disktune::SplitList(argv[++i])) {
        args.ratios.push_back(std::atof(r.c_str()));
      }
    } else if (!std::strcmp(argv[i], "--issue-case")) {
      args.issue_case = true;
    } else {
      std::fprintf(stderr,
                   "usage: variable_density_range [--seeds S] [--kinds radial,linear,grid] "
                   "[--ratios 2,4,10] | --issue-case\n");
      return 2;
    }
  }
  return disktune::Run(args);
}

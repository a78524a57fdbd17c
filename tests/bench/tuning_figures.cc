// The figures of issue 3 (paper section 4): each phase's convergence from its starting state
// (density against attempts, Figure 6), the saturation level of each phase when the phases are
// chained as the tuner chains them, randomness at every saturated state beside plain MPS
// (|psi6| and the periodogram, Figure 8), and the densest and sparsest densities the automatic
// tuner reaches. Every state is verified. Phases this build lacks are skipped.
//
//   tuning_figures [--radius R] [--seeds S] [--convergence FILE.csv]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "server/engine/analysis/spectral_analysis.h"
#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/packing/packing_verifier.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"
#include "server/engine/tuning/density_tuner.h"
#include "server/engine/tuning/tuning_phase.h"

namespace disktune {
namespace {

struct Args {
  double radius = 0.01;
  int seeds = 5;
  std::string convergence = "tuning_convergence.csv";
};

// Runs one phase alone until a window of N attempts (4 N for crystal growth) moves fewer than
// 0.05% of the disks (the tuner's stall rule), writing (phase, seed, attempts, density) rows every
// N/10 attempts.
int64_t Saturate(TuningPhase phase, Packing& packing, uint64_t seed, std::ofstream* csv) {
  auto op = MakePhaseOperation(phase, packing);
  if (!op.ok()) return -1;
  TuningRng rng(seed);
  const int64_t n = packing.size();
  // Crystal growth gets a longer window, as DensityTuner gives it (crystal_window_factor).
  const bool crystal =
      phase == TuningPhase::kInjectCrystalGrowth || phase == TuningPhase::kEjectCrystalGrowth;
  const int64_t window = std::max<int64_t>(2000, n) * (crystal ? 4 : 1);
  const int64_t row_every = std::max<int64_t>(1, n / 10);
  int64_t attempts = 0, window_start = n;
  const int direction = Injects(phase) ? 1 : -1;
  if (csv) *csv << PhaseName(phase) << ',' << seed << ",0," << packing.density() << '\n';
  while (true) {
    (*op)->Attempt(packing, rng);
    ++attempts;
    if (csv && attempts % row_every == 0) {
      *csv << PhaseName(phase) << ',' << seed << ',' << attempts << ',' << packing.density()
           << '\n';
    }
    if (attempts % window == 0) {
      const int64_t progress = direction * (packing.size() - window_start);
      if (static_cast<double>(progress) < std::max(1.0, 0.0005 * static_cast<double>(n))) break;
      window_start = packing.size();
    }
  }
  return attempts;
}

void PrintState(const char* name, const Packing& packing, int64_t attempts, double seconds) {
  const auto stats = VerifyPacking(packing);
  const auto order = BondOrientationalOrder(packing);
  const auto spectrum = RadialPeriodogram(
      packing, static_cast<int>(2.5 * std::sqrt(static_cast<double>(packing.size()))));
  double peak_f = 0, peak_p = 0;
  if (spectrum.ok()) {
    for (size_t i = 0; i < spectrum->power.size(); ++i) {
      if (spectrum->power[i] > peak_p) peak_p = spectrum->power[i], peak_f = spectrum->frequency[i];
    }
  }
  std::printf("| %-26s | %7.4f | %7lld | %9lld | %6.1f | %-5s | %5.3f | %5.3f | %6.3f | %4.2f |\n",
              name, packing.density(), static_cast<long long>(packing.size()),
              static_cast<long long>(attempts), seconds,
              stats.ok() && stats->conflict_free && stats->maximal ? "yes" : "NO",
              order.ok() ? order->mean_local_psi6 : -1, order.ok() ? order->global_psi6 : -1,
              spectrum.ok() ? LowFrequencyPower(*spectrum) : -1, peak_f);
}

int Main(const Args& args) {
  const Domain domain = *Domain::PeriodicSquare(1.0);
  const SizingFunction sizing = *SizingFunction::Uniform(args.radius)->BindTo(domain);
  std::ofstream csv(args.convergence);
  csv << "phase,seed,attempts,density\n";
  std::printf(
      "Unit torus, r = %g, seed 1. Phases chained: each starts from the previous one's "
      "saturated state.\n\n",
      args.radius);
  std::printf("| %-26s | %7s | %7s | %9s | %6s | %-5s | %5s | %5s | %6s | %4s |\n", "state",
              "density", "disks", "attempts", "sec", "valid", "psi6l", "psi6g", "lowP", "peak");
  std::printf("|%s|\n", std::string(113, '-').c_str());
  const auto mps = SampleMaximalPoissonDisks(domain, sizing, 1);
  PrintState("mps", *mps, 0, 0);
  for (const auto& chain : {kInjectionPhases, kEjectionPhases}) {
    Packing packing = *mps;
    for (const TuningPhase phase : chain) {
      const auto t0 = std::chrono::steady_clock::now();
      const int64_t attempts = Saturate(phase, packing, 1, &csv);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (attempts < 0) {
        std::printf("| %-26s | (not in this build)\n", std::string(PhaseName(phase)).c_str());
        continue;
      }
      PrintState(std::string(PhaseName(phase)).c_str(), packing, attempts, s);
    }
  }
  // Each phase alone from MPS, for the convergence curves of Figure 6 (seeds 2..).
  for (int seed = 2; seed <= std::min(args.seeds, 3); ++seed) {
    for (const auto& chain : {kInjectionPhases, kEjectionPhases}) {
      for (const TuningPhase phase : chain) {
        Packing packing = *SampleMaximalPoissonDisks(domain, sizing, seed);
        Saturate(phase, packing, seed, &csv);
      }
    }
  }
  std::printf("\nAutomatic tuner towards the lattice limits, %d seeds:\n\n", args.seeds);
  std::printf(
      "| seed | densest | valid | sec | sparsest | valid | sec |\n|---|---|---|---|---|---|---|\n");
  double densest = 0, sparsest = 1;
  for (int seed = 1; seed <= args.seeds; ++seed) {
    double reached[2], secs[2];
    bool valid[2];
    int k = 0;
    for (const double target : {kDensestDensity, kSparsestDensity}) {
      Packing packing = *SampleMaximalPoissonDisks(domain, sizing, 100 + seed);
      TuningOptions options;
      options.target_density = target;
      options.seed = static_cast<uint64_t>(seed);
      auto tuner = DensityTuner::Create(packing, options);
      const auto t0 = std::chrono::steady_clock::now();
      tuner->RunToStop(packing, RunControl());
      secs[k] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const auto stats = VerifyPacking(packing);
      valid[k] = stats.ok() && stats->conflict_free && stats->maximal;
      reached[k++] = packing.density();
    }
    densest = std::max(densest, reached[0]);
    sparsest = std::min(sparsest, reached[1]);
    std::printf("| %d | %.4f | %s | %.1f | %.4f | %s | %.1f |\n", seed, reached[0],
                valid[0] ? "yes" : "NO", secs[0], reached[1], valid[1] ? "yes" : "NO", secs[1]);
  }
  std::printf("\nDensest %.4f, sparsest %.4f. Convergence rows: %s\n", densest, sparsest,
              args.convergence.c_str());
  return 0;
}

}  // namespace
}  // namespace disktune

int main(int argc, char** argv) {
  disktune::Args args;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--radius")) {
      args.radius = std::atof(argv[i + 1]);
    } else if (!std::strcmp(argv[i], "--seeds")) {
      args.seeds = std::atoi(argv[i + 1]);
    } else if (!std::strcmp(argv[i], "--convergence")) {
      args.convergence = argv[i + 1];
    } else {
      std::fprintf(stderr, "usage: %s [--radius R] [--seeds S] [--convergence FILE.csv]\n",
                   argv[0]);
      return 2;
    }
  }
  if (!(args.radius > 0 && args.radius <= 0.25) || args.seeds < 1) {
    std::fprintf(stderr, "--radius must be in (0, 0.25] and --seeds >= 1\n");
    return 2;
  }
  return disktune::Main(args);
}

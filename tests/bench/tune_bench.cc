// Density-tuning speed (guide section 6: linear in N, at least 200,000 applied changes/s; issue 3:
// 10^6 disks from 0.55 to 0.75 in under 10 s). Each run starts from a fresh MPS of the unit torus
// (sampled outside the timed region) and tunes it with the automatic policy.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <numbers>
#include <optional>

#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"
#include "server/engine/tuning/density_tuner.h"
#include "tests/bench/baselines.h"

namespace disktune {
namespace {

double RadiusForCount(double n) { return std::sqrt(0.547 * 4 / (std::numbers::pi * n)); }

// Args: disk count, target density in thousandths.
void BM_TuneUniformTorus(benchmark::State& state) {
  const Domain domain = *Domain::PeriodicSquare(1.0);
  const SizingFunction sizing =
      *SizingFunction::Uniform(RadiusForCount(static_cast<double>(state.range(0))))->BindTo(domain);
  const double target = static_cast<double>(state.range(1)) / 1000;
  int64_t changes = 0, applied = 0, attempts = 0, disks = 0;
  double density = 0;
  uint64_t seed = 1;
  for (auto _ : state) {
    state.PauseTiming();
    auto packing = SampleMaximalPoissonDisks(domain, sizing, seed);
    TuningOptions options;
    options.target_density = target;
    options.seed = seed++;
    auto tuner = DensityTuner::Create(*packing, options);
    if (!packing.ok() || !tuner.ok()) {
      state.SkipWithError("setup failed");
      return;
    }
    state.ResumeTiming();
    const TuningResult r = tuner->RunToStop(*packing, RunControl());
    changes += r.progress.changes();
    applied += r.progress.applied;
    attempts += r.progress.attempts;
    disks = packing->size();
    density = packing->density();
  }
  state.counters["disks"] = static_cast<double>(disks);
  state.counters["density"] = density;
  state.counters["changes_per_s"] =
      benchmark::Counter(static_cast<double>(changes), benchmark::Counter::kIsRate);
  state.counters["applied_per_s"] =
      benchmark::Counter(static_cast<double>(applied), benchmark::Counter::kIsRate);
  state.counters["attempts_per_s"] =
      benchmark::Counter(static_cast<double>(attempts), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TuneUniformTorus)
    ->Args({10'000, 750})
    ->Args({100'000, 750})
    ->Args({1'000'000, 750})
    ->Args({10'000, 700})
    ->Args({100'000, 700})
    ->Args({1'000'000, 700})
    ->Args({10'000, 400})
    ->Args({100'000, 400})
    ->Args({1'000'000, 400})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// The same run's baselines (tests/bench/baselines.h): report ratios to them.
BENCHMARK(BM_BaselineGridDarts)->Arg(1'000'000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BaselineMemoryCopy)->Unit(benchmark::kMillisecond);

// Change tracking (issue 12: a durable store logs each slice's changes): the same tune in 50 ms
// slices as the service runs it, with tracking off (range(1) = 0) or on and the changes taken
// after every slice (1), alternating. Tracking must not slow tuning.
void BM_TuneSlicesTracked(benchmark::State& state) {
  const Domain domain = *Domain::PeriodicSquare(1.0);
  const SizingFunction sizing =
      *SizingFunction::Uniform(RadiusForCount(static_cast<double>(state.range(0))))->BindTo(domain);
  const bool tracked = state.range(1) != 0;
  double changes_taken = 0, slices = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto packing = SampleMaximalPoissonDisks(domain, sizing, 1);
    TuningOptions options;
    options.target_density = 0.75;
    options.seed = 1;
    auto tuner = DensityTuner::Create(*packing, options);
    if (!packing.ok() || !tuner.ok()) {
      state.SkipWithError("setup failed");
      return;
    }
    if (tracked) packing->StartTrackingChanges();
    state.ResumeTiming();
    const RunControl control;
    std::optional<TuningResult> result;
    while (!result.has_value()) {
      const auto slice_end = std::chrono::steady_clock::now() + std::chrono::milliseconds(50);
      do {
        result = tuner->Run(*packing, control, RunControl::Clock::time_point::min());
      } while (!result.has_value() && std::chrono::steady_clock::now() < slice_end);
      ++slices;
      if (tracked) changes_taken += static_cast<double>(packing->TakeChanges().after.size());
    }
    benchmark::DoNotOptimize(packing->size());
  }
  state.counters["slices"] = slices;
  state.counters["slots_logged"] = changes_taken;
}
BENCHMARK(BM_TuneSlicesTracked)
    ->Args({1'000'000, 0})
    ->Args({1'000'000, 1})
    ->Args({1'000'000, 0})
    ->Args({1'000'000, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace
}  // namespace disktune

BENCHMARK_MAIN();

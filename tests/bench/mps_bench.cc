// MPS throughput (guide section 6: at least 1,000,000 disks/s on the unit torus).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/packing/packing_verifier.h"
#include "server/engine/sampling/boundary_sampling.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"
#include "tests/bench/baselines.h"

namespace disktune {
namespace {

// The radius whose MPS of the unit torus holds about n disks (density 0.547).
double RadiusForCount(double n) { return std::sqrt(0.547 * 4 / (std::numbers::pi * n)); }

void BM_MpsUniformTorus(benchmark::State& state) {
  const Domain domain = *Domain::PeriodicSquare(1.0);
  const SizingFunction sizing =
      *SizingFunction::Uniform(RadiusForCount(static_cast<double>(state.range(0))))->BindTo(domain);
  int64_t disks = 0;
  uint64_t seed = 1;
  for (auto _ : state) {
    auto packing = SampleMaximalPoissonDisks(domain, sizing, seed++);
    if (!packing.ok()) {
      state.SkipWithError(packing.status().ToString().c_str());
      return;
    }
    disks += packing->size();
    benchmark::DoNotOptimize(packing->centers().data());
  }
  state.counters["disks"] = static_cast<double>(disks) / state.iterations();
  state.counters["disks_per_s"] =
      benchmark::Counter(static_cast<double>(disks), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MpsUniformTorus)
    ->Arg(10'000)
    ->Arg(100'000)
    ->Arg(1'000'000)
    ->Unit(benchmark::kMillisecond);

// Radial sizing on the unit torus: r grows from r0 at the centre with slope 0.5, clamped to
// [r0, 2.5 r0]; r0 is chosen so that the packing holds about range(0) disks.
void BM_MpsRadialTorus(benchmark::State& state) {
  const Domain domain = *Domain::PeriodicSquare(1.0);
  const double r0 = RadiusForCount(static_cast<double>(state.range(0))) * 0.4;
  auto sizing = SizingFunction::Radial({0.5, 0.5}, r0, 0.5, r0, 2.5 * r0);
  if (!sizing.ok()) {
    state.SkipWithError(sizing.status().ToString().c_str());
    return;
  }
  auto bound = sizing->BindTo(domain);
  if (!bound.ok()) {
    state.SkipWithError(bound.status().ToString().c_str());
    return;
  }
  int64_t disks = 0;
  uint64_t seed = 1;
  for (auto _ : state) {
    auto packing = SampleMaximalPoissonDisks(domain, *bound, seed++);
    if (!packing.ok()) {
      state.SkipWithError(packing.status().ToString().c_str());
      return;
    }
    disks += packing->size();
  }
  state.counters["disks"] = static_cast<double>(disks) / state.iterations();
  state.counters["disks_per_s"] =
      benchmark::Counter(static_cast<double>(disks), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MpsRadialTorus)->Arg(100'000)->Unit(benchmark::kMillisecond);

// The L-shape with two holes of tests/data at r = 0.001 (about 470k disks): plain MPS
// (range(1) = 0) and boundary-conforming (range(1) = 1: boundary sampling, then MPS around the
// pinned disks).
void BM_MpsPolygon(benchmark::State& state) {
  std::ifstream in(std::string(DISKTUNE_TEST_DATA_DIR) + "/l_shape_holes.wkt");
  std::stringstream text;
  text << in.rdbuf();
  auto domain = Domain::FromWkt(text.str());
  if (!domain.ok()) {
    state.SkipWithError(domain.status().ToString().c_str());
    return;
  }
  const SizingFunction sizing = *SizingFunction::Uniform(0.001)->BindTo(*domain);
  const bool conforming = state.range(0) != 0;
  int64_t disks = 0, pinned = 0;
  uint64_t seed = 1;
  for (auto _ : state) {
    auto packing = conforming ? SampleBoundaryConformingPacking(*domain, sizing, seed++)
                              : SampleMaximalPoissonDisks(*domain, sizing, seed++);
    if (!packing.ok()) {
      state.SkipWithError(packing.status().ToString().c_str());
      return;
    }
    disks += packing->size();
    pinned += packing->pinned_count();
  }
  state.counters["disks"] = static_cast<double>(disks) / state.iterations();
  state.counters["pinned"] = static_cast<double>(pinned) / state.iterations();
  state.counters["disks_per_s"] =
      benchmark::Counter(static_cast<double>(disks), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MpsPolygon)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// The creates of issue 9 that came out non-maximal (gap 1.5e-7 r): the unit torus at
// r = 0.00037322 (5.0 M disks, the server's default cap; seeds 3, 100 and 101) and r = 0.0006
// (1.9 M; seeds 2 and 3). range(0) is r in units of 1e-8, range(1) the seed. Each is sampled,
// then verified; a packing that is not maximal and conflict-free is an error.
void BM_MpsLargeTorusVerified(benchmark::State& state) {
  const Domain domain = *Domain::PeriodicSquare(1.0);
  const double r = static_cast<double>(state.range(0)) * 1e-8;
  const SizingFunction sizing = *SizingFunction::Uniform(r)->BindTo(domain);
  const auto seed = static_cast<uint64_t>(state.range(1));
  double sample_s = 0, verify_s = 0, gap = 0;
  int64_t disks = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    auto packing = SampleMaximalPoissonDisks(domain, sizing, seed);
    const auto t1 = std::chrono::steady_clock::now();
    if (!packing.ok()) {
      state.SkipWithError(packing.status().ToString().c_str());
      return;
    }
    auto stats = VerifyPacking(*packing);
    const auto t2 = std::chrono::steady_clock::now();
    if (!stats.ok() || !stats->conflict_free || !stats->maximal) {
      state.SkipWithError(stats.ok() ? "the packing failed verification"
                                     : stats.status().ToString().c_str());
      return;
    }
    sample_s += std::chrono::duration<double>(t1 - t0).count();
    verify_s += std::chrono::duration<double>(t2 - t1).count();
    gap = std::max(gap, stats->max_gap_ratio - 1);
    disks = static_cast<int64_t>(packing->size());
  }
  state.counters["disks"] = static_cast<double>(disks);
  state.counters["sample_s"] = sample_s / state.iterations();
  state.counters["verify_s"] = verify_s / state.iterations();
  state.counters["gap_minus_1"] = gap;
}
BENCHMARK(BM_MpsLargeTorusVerified)
    ->Args({37322, 3})
    ->Args({37322, 100})
    ->Args({37322, 101})
    ->Args({60000, 2})
    ->Args({60000, 3})
    ->Iterations(1)
    ->Unit(benchmark::kSecond);

// The same run's baselines (tests/bench/baselines.h): report ratios to them.
BENCHMARK(BM_BaselineGridDarts)->Arg(1'000'000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BaselineMemoryCopy)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace disktune

BENCHMARK_MAIN();

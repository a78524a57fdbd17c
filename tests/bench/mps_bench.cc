// MPS throughput (guide section 6: at least 1,000,000 disks/s on the unit torus).
#include <benchmark/benchmark.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include "server/engine/boundary_sampling.h"
#include "server/engine/domain.h"
#include "server/engine/maximal_poisson_disk_sampling.h"
#include "server/engine/sizing_function.h"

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

}  // namespace
}  // namespace disktune

BENCHMARK_MAIN();

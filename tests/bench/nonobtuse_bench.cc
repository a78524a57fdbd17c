// Non-obtuse tuning at scale (issue 11: a 10^5-vertex uniform torus in under 10 s, linear from
// 10^4 to 10^6). Each iteration tunes a fresh copy of one MPS (sampled outside the timed loop);
// the baseline of the same run is one Delaunay mesh and its quality figures of that MPS, which
// the tuner itself builds twice (before and after).
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <optional>

#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/mesh/delaunay_mesh.h"
#include "server/engine/mesh/mesh_quality.h"
#include "server/engine/nonobtuse/non_obtuse_tuner.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"

namespace disktune {
namespace {

double RadiusForCount(double n) { return std::sqrt(0.547 * 4 / (std::numbers::pi * n)); }

std::optional<Packing> TorusMps(int64_t n) {
  const Domain domain = *Domain::PeriodicSquare(1.0);
  const SizingFunction sizing =
      *SizingFunction::Uniform(RadiusForCount(static_cast<double>(n)))->BindTo(domain);
  auto packing = SampleMaximalPoissonDisks(domain, sizing, 7);
  if (!packing.ok()) return std::nullopt;
  return *std::move(packing);
}

void BM_NonObtuseTorus(benchmark::State& state) {
  const std::optional<Packing> mps = TorusMps(state.range(0));
  if (!mps.has_value()) {
    state.SkipWithError("MPS failed");
    return;
  }
  NonObtuseResult last;
  for (auto _ : state) {
    state.PauseTiming();
    Packing packing = *mps;
    state.ResumeTiming();
    auto tuner = NonObtuseTuner::Create(packing, {});
    if (!tuner.ok()) {
      state.SkipWithError(tuner.status().ToString().c_str());
      return;
    }
    auto result = tuner->RunToStop(packing, RunControl());
    if (!result.ok()) {
      state.SkipWithError(result.status().ToString().c_str());
      return;
    }
    last = *std::move(result);
  }
  const double n = static_cast<double>(mps->size());
  state.counters["disks"] = n;
  state.counters["obtuse_before"] = static_cast<double>(last.initial_quality.obtuse_count);
  state.counters["obtuse_after"] = static_cast<double>(last.final_quality.obtuse_count);
  state.counters["passes"] = static_cast<double>(last.progress.passes);
  state.counters["v_change_pct"] = 100.0 * (static_cast<double>(last.progress.disk_count) - n) / n;
  state.counters["disks_per_s"] =
      benchmark::Counter(n * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_NonObtuseTorus)
    ->Arg(10'000)
    ->Arg(100'000)
    ->Arg(1'000'000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// The baseline: one mesh and its figures of the same MPS.
void BM_MeshBaseline(benchmark::State& state) {
  const std::optional<Packing> mps = TorusMps(state.range(0));
  if (!mps.has_value()) {
    state.SkipWithError("MPS failed");
    return;
  }
  for (auto _ : state) {
    auto mesh = DelaunayMesh(*mps);
    auto quality = mesh.ok() ? ComputeMeshQuality(*mesh) : absl::StatusOr<MeshQuality>();
    benchmark::DoNotOptimize(quality);
  }
  state.counters["disks"] = static_cast<double>(mps->size());
}
BENCHMARK(BM_MeshBaseline)
    ->Arg(10'000)
    ->Arg(100'000)
    ->Arg(1'000'000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace
}  // namespace disktune

BENCHMARK_MAIN();

// VerifyPacking throughput (guide section 6: 1 M disks verified in under 2 s). Each packing is
// sampled once, outside the timed loop; every iteration verifies it and checks the verdict.
#include <benchmark/benchmark.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

#include "absl/status/statusor.h"
#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/packing/packing.h"
#include "server/engine/packing/packing_verifier.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"
#include "tests/bench/baselines.h"

namespace disktune {
namespace {

constexpr uint64_t kSeed = 7;

// The radius whose MPS of a domain of this area holds about n disks (density 0.547).
double RadiusForCount(double n, double area = 1.0) {
  return std::sqrt(0.547 * 4 * area / (std::numbers::pi * n));
}

absl::StatusOr<Packing> SamplePacking(const Domain& domain, const SizingFunction& sizing) {
  absl::StatusOr<SizingFunction> bound = sizing.BindTo(domain);
  if (!bound.ok()) return bound.status();
  return SampleMaximalPoissonDisks(domain, *bound, kSeed);
}

// Verifies `packing` once per iteration; skips with an error unless it is conflict-free and
// maximal, so a fast but wrong verifier cannot post a figure.
void RunVerify(benchmark::State& state, const absl::StatusOr<Packing>& packing) {
  if (!packing.ok()) {
    state.SkipWithError(packing.status().ToString().c_str());
    return;
  }
  int64_t disks = 0;
  for (auto _ : state) {
    absl::StatusOr<PackingStats> stats = VerifyPacking(*packing);
    if (!stats.ok()) {
      state.SkipWithError(stats.status().ToString().c_str());
      return;
    }
    if (!stats->conflict_free || !stats->maximal) {
      const std::string why = "the sampled packing failed verification: conflict_free=" +
                              std::to_string(stats->conflict_free) +
                              " maximal=" + std::to_string(stats->maximal);
      state.SkipWithError(why.c_str());
      return;
    }
    disks += stats->disk_count;
  }
  state.counters["disks"] = static_cast<double>(packing->size());
  state.counters["disks_per_s"] =
      benchmark::Counter(static_cast<double>(disks), benchmark::Counter::kIsRate);
  // The session memory figure (guide section 6: under 64 bytes a disk, caches aside).
  state.counters["bytes_per_disk"] =
      static_cast<double>(packing->MemoryBytes()) / static_cast<double>(packing->size());
}

void BM_VerifyUniformTorus(benchmark::State& state) {
  const Domain domain = *Domain::PeriodicSquare(1.0);
  const SizingFunction sizing =
      *SizingFunction::Uniform(RadiusForCount(static_cast<double>(state.range(0))));
  RunVerify(state, SamplePacking(domain, sizing));
}
BENCHMARK(BM_VerifyUniformTorus)
    ->Arg(10'000)
    ->Arg(100'000)
    ->Arg(1'000'000)
    ->Unit(benchmark::kMillisecond);

// Radial sizing on the unit torus (the power-diagram path): mps_bench's field, r from r0 at the
// centre with slope 0.5, clamped to [r0, 2.5 r0], but with r0 scaled by 0.4 rather than 0.6 so
// the packing holds about range(0) disks (0.6 gives about 0.45 range(0)).
void BM_VerifyRadialTorus(benchmark::State& state) {
  const Domain domain = *Domain::PeriodicSquare(1.0);
  const double r0 = RadiusForCount(static_cast<double>(state.range(0))) * 0.4;
  absl::StatusOr<SizingFunction> sizing = SizingFunction::Radial({0.5, 0.5}, r0, 0.5, r0, 2.5 * r0);
  if (!sizing.ok()) {
    state.SkipWithError(sizing.status().ToString().c_str());
    return;
  }
  RunVerify(state, SamplePacking(domain, *sizing));
}
BENCHMARK(BM_VerifyRadialTorus)->Arg(100'000)->Unit(benchmark::kMillisecond);

absl::StatusOr<Domain> ReadWktDomain(const std::string& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError("cannot read " + path);
  std::stringstream text;
  text << in.rdbuf();
  return Domain::FromWkt(text.str());
}

// Uniform sizing on an L-shape with two square holes (boundary crossings and domain vertices).
void BM_VerifyUniformLShape(benchmark::State& state) {
  const absl::StatusOr<Domain> domain =
      ReadWktDomain(std::string(DISKTUNE_TEST_DATA_DIR) + "/l_shape_holes.wkt");
  if (!domain.ok()) {
    state.SkipWithError(domain.status().ToString().c_str());
    return;
  }
  const SizingFunction sizing =
      *SizingFunction::Uniform(RadiusForCount(static_cast<double>(state.range(0)), domain->area()));
  RunVerify(state, SamplePacking(*domain, sizing));
}
BENCHMARK(BM_VerifyUniformLShape)->Arg(100'000)->Unit(benchmark::kMillisecond);

// The same run's baselines (tests/bench/baselines.h): report ratios to them.
BENCHMARK(BM_BaselineGridDarts)->Arg(1'000'000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BaselineMemoryCopy)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace disktune

BENCHMARK_MAIN();

// Surface figures (issue 13): GetMesh's reference comparison (3D point-set distances between two
// MPS of the same sphere, N against N) and Analyze's g(r) and local psi6 on a sphere, at 10^4 and
// 10^5 disks. The packings are sampled once outside the timed loops. Expected linear in N (a
// grid, no pair search): on this machine the 10^5 rows took 12 to 18 times the 10^4 ones (8.5 ->
// 150 ms, 20 -> 277 ms, 16 -> 192 ms; the larger sets outgrow the caches). d_H / r stays below 1:
// two maximal packings of one surface are each within r of the other.
//   build/tests/bench/surface_analysis_bench
#include <cmath>
#include <map>
#include <memory>
#include <numbers>
#include <utility>

#include "benchmark/benchmark.h"
#include "server/engine/analysis/reference_comparison.h"
#include "server/engine/analysis/surface_analysis.h"
#include "server/engine/sampling/surface_mps.h"
#include "tests/engine/surface_test_util.h"

namespace disktune {
namespace {

const SurfaceMesh& Sphere() {
  static const SurfaceMesh sphere = MakeSurface(IcosphereMesh(1, 5));
  return sphere;
}

// Two MPS of about n disks (seeds 1 and 2), sampled once a size.
const std::pair<SurfacePacking, SurfacePacking>& PackingsOf(int64_t n) {
  static std::map<int64_t, std::unique_ptr<std::pair<SurfacePacking, SurfacePacking>>> cache;
  auto& entry = cache[n];
  if (entry == nullptr) {
    const double r =
        std::sqrt(0.547 * 4 * Sphere().area() / (std::numbers::pi * static_cast<double>(n)));
    entry = std::make_unique<std::pair<SurfacePacking, SurfacePacking>>(
        *SampleSurfaceMaximalPoissonDisks(Sphere(), r, 1),
        *SampleSurfaceMaximalPoissonDisks(Sphere(), r, 2));
  }
  return *entry;
}

void BM_SurfaceReferenceComparison(benchmark::State& state) {
  const auto& [a, b] = PackingsOf(state.range(0));
  double hausdorff = 0;
  for (auto _ : state) {
    hausdorff = CompareSurfaceWithInitial(Sphere(), a.centres, b.centres)->distance->hausdorff;
    benchmark::DoNotOptimize(hausdorff);
  }
  state.counters["disks"] = static_cast<double>(a.centres.size());
  state.counters["d_H/r"] = hausdorff / a.radius;
}
BENCHMARK(BM_SurfaceReferenceComparison)->Arg(10'000)->Arg(100'000)->Unit(benchmark::kMillisecond);

void BM_SurfaceRadialDistribution(benchmark::State& state) {
  const SurfacePacking& packing = PackingsOf(state.range(0)).first;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ComputeSurfaceRadialDistribution(Sphere(), packing)->value.data());
  }
  state.counters["disks"] = static_cast<double>(packing.centres.size());
}
BENCHMARK(BM_SurfaceRadialDistribution)->Arg(10'000)->Arg(100'000)->Unit(benchmark::kMillisecond);

void BM_SurfaceLocalPsi6(benchmark::State& state) {
  const SurfacePacking& packing = PackingsOf(state.range(0)).first;
  double psi6 = 0;
  for (auto _ : state) {
    psi6 = *SurfaceMeanLocalPsi6(Sphere(), packing);
    benchmark::DoNotOptimize(psi6);
  }
  state.counters["disks"] = static_cast<double>(packing.centres.size());
  state.counters["psi6"] = psi6;
}
BENCHMARK(BM_SurfaceLocalPsi6)->Arg(10'000)->Arg(100'000)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace disktune

BENCHMARK_MAIN();

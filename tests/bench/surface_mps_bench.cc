// Surface MPS (issue 13): a packing of about 10^4 disks on an icosphere of 20,480 triangles, and
// its verification and restricted Delaunay mesh, beside the planar sampler on a torus with the same
// disk count in the same run as the baseline (the ratio carries over between machines). Goal: under
// 2 s.
//   build/tests/bench/surface_mps_bench --benchmark_counters_tabular=true
#include <cmath>
#include <numbers>
#include <string>

#include "benchmark/benchmark.h"
#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/mesh/restricted_delaunay_mesh.h"
#include "server/engine/packing/surface_packing_verifier.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"
#include "server/engine/sampling/surface_mps.h"
#include "tests/engine/surface_test_util.h"

namespace disktune {
namespace {

// r for about n disks on an area: n pi r^2 / 4 = 0.547 area.
double RadiusFor(double area, double n) {
  return std::sqrt(0.547 * 4 * area / (std::numbers::pi * n));
}

void BM_SurfaceMps(benchmark::State& state) {
  const SurfaceMesh sphere = MakeSurface(IcosphereMesh(1, 5));
  const double r = RadiusFor(sphere.area(), static_cast<double>(state.range(0)));
  int64_t disks = 0;
  uint64_t seed = 1;
  for (auto _ : state) {
    const SurfacePacking packing = *SampleSurfaceMaximalPoissonDisks(sphere, r, seed++);
    disks = static_cast<int64_t>(packing.centres.size());
    benchmark::DoNotOptimize(packing.centres.data());
  }
  state.counters["disks"] = static_cast<double>(disks);
  state.counters["disks/s"] =
      benchmark::Counter(static_cast<double>(disks) * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SurfaceMps)->Arg(10000)->Unit(benchmark::kMillisecond);

void BM_SurfaceVerify(benchmark::State& state) {
  const SurfaceMesh sphere = MakeSurface(IcosphereMesh(1, 5));
  const double r = RadiusFor(sphere.area(), static_cast<double>(state.range(0)));
  const SurfacePacking packing = *SampleSurfaceMaximalPoissonDisks(sphere, r, 1);
  bool ok = true;
  for (auto _ : state) {
    const SurfacePackingStats stats = *VerifySurfacePacking(sphere, packing);
    ok = ok && stats.stats.conflict_free && stats.stats.maximal;
  }
  if (!ok) state.SkipWithError("the packing did not verify");
  state.counters["disks"] = static_cast<double>(packing.centres.size());
}
BENCHMARK(BM_SurfaceVerify)->Arg(10000)->Unit(benchmark::kMillisecond);

// The restricted Delaunay triangulation of that packing (the surface mesh), with its checks.
void BM_RestrictedDelaunay(benchmark::State& state) {
  const SurfaceMesh sphere = MakeSurface(IcosphereMesh(1, 5));
  const double r = RadiusFor(sphere.area(), static_cast<double>(state.range(0)));
  const SurfacePacking packing = *SampleSurfaceMaximalPoissonDisks(sphere, r, 1);
  int64_t triangles = 0;
  for (auto _ : state) {
    absl::StatusOr<SurfaceTriangleMesh> mesh = RestrictedDelaunayMesh(sphere, packing);
    if (!mesh.ok()) {
      state.SkipWithError(std::string(mesh.status().message()).c_str());
      break;
    }
    triangles = static_cast<int64_t>(mesh->triangles.size());
  }
  state.counters["triangles"] = static_cast<double>(triangles);
}
BENCHMARK(BM_RestrictedDelaunay)->Arg(10000)->Unit(benchmark::kMillisecond);

// The baseline: the planar sampler, the same disk count on the unit torus.
void BM_TorusMpsBaseline(benchmark::State& state) {
  const Domain torus = *Domain::PeriodicSquare(1);
  const SizingFunction sizing =
      *SizingFunction::Uniform(RadiusFor(1, static_cast<double>(state.range(0))))->BindTo(torus);
  uint64_t seed = 1;
  for (auto _ : state) {
    benchmark::DoNotOptimize(SampleMaximalPoissonDisks(torus, sizing, seed++)->size());
  }
}
BENCHMARK(BM_TorusMpsBaseline)->Arg(10000)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace disktune

BENCHMARK_MAIN();

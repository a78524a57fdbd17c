// Meshing and mesh quality at scale (issue 4: mesh of 10^6 disks). The packing is sampled once
// outside the timed loop; every iteration checks the mesh (2N triangles on the torus).
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>

#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/mesh/delaunay_mesh.h"
#include "server/engine/mesh/mesh_quality.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"

namespace disktune {
namespace {

double RadiusForCount(double n) { return std::sqrt(0.547 * 4 / (std::numbers::pi * n)); }

void BM_DelaunayMeshTorus(benchmark::State& state) {
  const Domain domain = *Domain::PeriodicSquare(1.0);
  const SizingFunction sizing =
      *SizingFunction::Uniform(RadiusForCount(static_cast<double>(state.range(0))))->BindTo(domain);
  const auto packing = SampleMaximalPoissonDisks(domain, sizing, 7);
  if (!packing.ok()) {
    state.SkipWithError(packing.status().ToString().c_str());
    return;
  }
  double max_angle = 0;
  for (auto _ : state) {
    auto mesh = DelaunayMesh(*packing);
    if (!mesh.ok() || static_cast<int64_t>(mesh->triangles.size()) != 2 * packing->size()) {
      state.SkipWithError("the torus mesh must have 2N triangles");
      return;
    }
    auto quality = ComputeMeshQuality(*mesh, {});
    if (!quality.ok()) {
      state.SkipWithError(quality.status().ToString().c_str());
      return;
    }
    max_angle = quality->max_angle_deg;
  }
  state.counters["disks"] = static_cast<double>(packing->size());
  state.counters["max_angle"] = max_angle;
  state.counters["disks_per_s"] = benchmark::Counter(
      static_cast<double>(packing->size()) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DelaunayMeshTorus)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace disktune

BENCHMARK_MAIN();

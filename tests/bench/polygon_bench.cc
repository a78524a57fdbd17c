// Cost of jagged polygon boundaries against vertex count (issue 9 item 2): domain construction
// (WKT parsing, validation, edge index) plus MPS, and boundary-conforming packings, over sawtooth
// polygons of 10^3 to 10^6 vertices. Each sawtooth is paired with a baseline of the same vertex
// count and radius in the same run, whose cost was near linear already:
//  - BM_SawtoothSquare: the unit square with a sawtooth of thin teeth, 0.3 r tall, along its
//    bottom side, r = 0.01 (about 7,000 disks at every size, so the boundary is the whole
//    difference); baseline BM_RegularPolygon, the regular n-gon inscribed in the square.
//  - BM_SawtoothStrip: a strip n/2 long and 10 high whose bottom is a sawtooth of unit teeth,
//    r = 2 (disks grow with n, about one a vertex): the shape that made CreateSession quadratic;
//    baseline BM_ThinRectangle, the 4-vertex rectangle of the same box and radius.
// Vertices per second of wall time (the n_per_s counter; wall time, as the sampler is threaded)
// flat across sizes means linear scaling. Run:
//   build/tests/bench/polygon_bench --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <sstream>
#include <string>

#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/sampling/boundary_sampling.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"

namespace disktune {
namespace {

constexpr double kSquareRadius = 0.01;
constexpr double kStripRadius = 2;

// The unit square whose bottom side is m teeth of width 1/m and height `tooth`: 2m + 3 vertices.
std::string SawtoothSquareWkt(int64_t vertices, double tooth) {
  const int64_t m = std::max<int64_t>(1, (vertices - 3) / 2);
  std::ostringstream out;
  out.precision(17);
  out << "POLYGON ((";
  for (int64_t k = 0; k < m; ++k) {
    out << static_cast<double>(k) / m << " 0, " << (k + 0.5) / m << " " << tooth << ", ";
  }
  out << "1 0, 1 1, 0 1, 0 0))";
  return out.str();
}

// The WKT closing vertex counts against the reader's cap of 10^6: one fewer distinct vertex.
std::string RegularPolygonWkt(int64_t points) {
  const int64_t vertices = points - 1;
  std::ostringstream out;
  out.precision(17);
  out << "POLYGON ((";
  for (int64_t k = 0; k <= vertices; ++k) {
    const double t = 2 * std::numbers::pi * static_cast<double>(k % vertices) / vertices;
    out << (k > 0 ? ", " : "") << 0.5 + 0.5 * std::cos(t) << " " << 0.5 + 0.5 * std::sin(t);
  }
  out << "))";
  return out.str();
}

// A strip m long and 10 high whose bottom is m unit teeth of height 1: 2m + 3 vertices.
std::string SawtoothStripWkt(int64_t vertices) {
  const int64_t m = std::max<int64_t>(1, (vertices - 3) / 2);
  std::ostringstream out;
  out << "POLYGON ((";
  for (int64_t k = 0; k < m; ++k) out << k << " 0, " << k << ".5 1, ";
  out << m << " 0, " << m << " 10, 0 10, 0 0))";
  return out.str();
}

std::string ThinRectangleWkt(int64_t vertices) {
  const int64_t m = std::max<int64_t>(1, (vertices - 3) / 2);
  std::ostringstream out;
  out << "POLYGON ((0 0, " << m << " 0, " << m << " 10, 0 10, 0 0))";
  return out.str();
}

// Domain construction from the WKT and then a packing, once per iteration, as CreateSession does.
void RunCreate(benchmark::State& state, const std::string& wkt, double radius, bool conforming) {
  int64_t disks = 0;
  int64_t vertices = 0;
  uint64_t seed = 1;
  for (auto _ : state) {
    absl::StatusOr<Domain> domain = Domain::FromWkt(wkt);
    if (!domain.ok()) {
      state.SkipWithError(domain.status().ToString().c_str());
      return;
    }
    const SizingFunction sizing = *SizingFunction::Uniform(radius)->BindTo(*domain);
    absl::StatusOr<Packing> packing = conforming
                                          ? SampleBoundaryConformingPacking(*domain, sizing, seed++)
                                          : SampleMaximalPoissonDisks(*domain, sizing, seed++);
    if (!packing.ok()) {
      state.SkipWithError(packing.status().ToString().c_str());
      return;
    }
    disks += packing->size();
    vertices = static_cast<int64_t>(domain->boundary().size());
    state.counters["boundary_work"] = EstimateMpsBoundaryWork(*domain, sizing);
  }
  state.counters["vertices"] = static_cast<double>(vertices);
  state.counters["disks"] = static_cast<double>(disks) / state.iterations();
  // Per nominal size n = range(0) (the thin rectangle pairs with the strip of n vertices).
  state.counters["n_per_s"] = benchmark::Counter(
      static_cast<double>(state.range(0)) * static_cast<double>(state.iterations()),
      benchmark::Counter::kIsRate);
}

void BM_SawtoothSquare(benchmark::State& state) {
  RunCreate(state, SawtoothSquareWkt(state.range(0), 0.3 * kSquareRadius), kSquareRadius,
            state.range(1) != 0);
}
void BM_RegularPolygon(benchmark::State& state) {
  RunCreate(state, RegularPolygonWkt(state.range(0)), kSquareRadius, state.range(1) != 0);
}
void BM_SawtoothStrip(benchmark::State& state) {
  RunCreate(state, SawtoothStripWkt(state.range(0)), kStripRadius, state.range(1) != 0);
}
void BM_ThinRectangle(benchmark::State& state) {
  RunCreate(state, ThinRectangleWkt(state.range(0)), kStripRadius, state.range(1) != 0);
}

// range(0): vertices; range(1): 1 for a boundary-conforming packing.
void SquareSizes(benchmark::internal::Benchmark* b) {
  for (int conforming = 0; conforming <= 1; ++conforming) {
    for (int64_t n : {1'000, 10'000, 100'000, 1'000'000}) b->Args({n, conforming});
  }
  b->ArgNames({"vertices", "conforming"})->Unit(benchmark::kMillisecond)->UseRealTime();
}
void StripSizes(benchmark::internal::Benchmark* b) {
  for (int conforming = 0; conforming <= 1; ++conforming) {
    for (int64_t n : {1'000, 10'000, 100'000, 1'000'000}) b->Args({n, conforming});
  }
  b->ArgNames({"vertices", "conforming"})->Unit(benchmark::kMillisecond)->UseRealTime();
}
BENCHMARK(BM_SawtoothSquare)->Apply(SquareSizes);
BENCHMARK(BM_RegularPolygon)->Apply(SquareSizes);
BENCHMARK(BM_SawtoothStrip)->Apply(StripSizes);
BENCHMARK(BM_ThinRectangle)->Apply(StripSizes);

}  // namespace
}  // namespace disktune

BENCHMARK_MAIN();

// Analysis of 10^5 disks (issue 4): the periodogram at Analyze's default max frequency (its work
// budget lowers it to m = 499 at this size), |psi6| and g(r). The packing is sampled once outside
// the timed loops.
#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <memory>
#include <numbers>

#include "server/engine/analysis/radial_distribution.h"
#include "server/engine/analysis/spectral_analysis.h"
#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"
#include "server/service/packing_service_impl.h"

namespace disktune {
namespace {

double RadiusForCount(double n) { return std::sqrt(0.547 * 4 / (std::numbers::pi * n)); }

const Packing& MpsOf(int64_t n) {
  // One packing a size for the whole run (sampling is not what is measured).
  static std::map<int64_t, std::unique_ptr<Packing>> packings;
  std::unique_ptr<Packing>& packing = packings[n];
  if (packing == nullptr) {
    const Domain domain = *Domain::PeriodicSquare(1.0);
    const SizingFunction sizing =
        *SizingFunction::Uniform(RadiusForCount(static_cast<double>(n)))->BindTo(domain);
    packing = std::make_unique<Packing>(*SampleMaximalPoissonDisks(domain, sizing, 7));
  }
  return *packing;
}

void BM_Periodogram(benchmark::State& state) {
  const Packing& packing = MpsOf(state.range(0));
  const int m = *PeriodogramMaxFrequency(packing.size(), 0);
  double peak = 0;
  for (auto _ : state) {
    auto periodogram = ComputePeriodogram(packing, m);
    if (!periodogram.ok()) {
      state.SkipWithError(periodogram.status().ToString().c_str());
      return;
    }
    const RadialSpectrum spectrum = RadialAverage(*periodogram);
    size_t best = 0;
    for (size_t k = 0; k < spectrum.power.size(); ++k) {
      if (spectrum.power[k] > spectrum.power[best]) best = k;
    }
    peak = spectrum.frequency[best];
  }
  const double terms = static_cast<double>(packing.size()) * (m + 1.0) * (2.0 * m + 1.0);
  state.counters["disks"] = static_cast<double>(packing.size());
  state.counters["max_frequency"] = m;
  state.counters["peak_frequency"] = peak;
  // Complex multiply-adds a second (N (m + 1) (2m + 1) a periodogram).
  state.counters["terms_per_s"] =
      benchmark::Counter(terms * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Periodogram)->Arg(100'000)->Iterations(1)->Unit(benchmark::kSecond);

void BM_BondOrientationalOrder(benchmark::State& state) {
  const Packing& packing = MpsOf(state.range(0));
  double psi6 = 0;
  for (auto _ : state) {
    auto order = BondOrientationalOrder(packing);
    if (!order.ok()) {
      state.SkipWithError(order.status().ToString().c_str());
      return;
    }
    psi6 = order->mean_local_psi6;
  }
  state.counters["disks"] = static_cast<double>(packing.size());
  state.counters["mean_local_psi6"] = psi6;
  state.counters["disks_per_s"] = benchmark::Counter(
      static_cast<double>(packing.size()) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BondOrientationalOrder)->Arg(100'000)->Unit(benchmark::kMillisecond);

void BM_RadialDistribution(benchmark::State& state) {
  const Packing& packing = MpsOf(state.range(0));
  double tail = 0;
  for (auto _ : state) {
    auto g = ComputeRadialDistribution(packing);  // 100 bins to 4 d_hex
    if (!g.ok()) {
      state.SkipWithError(g.status().ToString().c_str());
      return;
    }
    tail = g->value.back();
  }
  state.counters["disks"] = static_cast<double>(packing.size());
  state.counters["g_at_4"] = tail;
  state.counters["disks_per_s"] = benchmark::Counter(
      static_cast<double>(packing.size()) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RadialDistribution)->Arg(100'000)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace disktune

BENCHMARK_MAIN();

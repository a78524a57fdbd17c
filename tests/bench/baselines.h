// Baselines measured in the same run as the figures they pair with (guide section 6): absolute
// speeds travel badly between machines of one kind, their ratio to these travels well.
//   BM_BaselineGridDarts: plain dart throwing on the unit torus with a background grid of cells
//     of side r / sqrt(2) (at most one disk a cell), 8 darts a disk of the MPS count, every dart
//     checked against its 5 x 5 cells: the memory-bound inner loop of every sampler, with none of
//     MPS's refinement. Reported as darts per second.
//   BM_BaselineMemoryCopy: memcpy of 64 MiB, bytes per second (the bandwidth that bounds the
//     sampler's and verifier's sweeps).
#ifndef DISKTUNE_TESTS_BENCH_BASELINES_H_
#define DISKTUNE_TESTS_BENCH_BASELINES_H_

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>
#include <vector>

#include "server/engine/base/random.h"

namespace disktune {

inline void BM_BaselineGridDarts(benchmark::State& state) {
  const double n = static_cast<double>(state.range(0));
  const double r = std::sqrt(0.547 * 4 / (std::numbers::pi * n));
  const int cells = static_cast<int>(std::floor(std::sqrt(2.0) / r));
  const double cell = 1.0 / cells;
  const int64_t darts = static_cast<int64_t>(8 * n);
  std::vector<float> xs(static_cast<size_t>(cells) * cells);
  std::vector<float> ys(xs.size());
  int64_t accepted = 0;
  uint64_t seed = 1;
  for (auto _ : state) {
    std::fill(xs.begin(), xs.end(), -1.0f);
    Xoshiro256PlusPlus rng(seed++);
    for (int64_t k = 0; k < darts; ++k) {
      const double x = static_cast<double>(rng.Next() >> 11) * 0x1.0p-53;
      const double y = static_cast<double>(rng.Next() >> 11) * 0x1.0p-53;
      const int i = std::min(static_cast<int>(x / cell), cells - 1);
      const int j = std::min(static_cast<int>(y / cell), cells - 1);
      if (xs[static_cast<size_t>(j) * cells + i] >= 0) continue;
      bool free = true;
      for (int dj = -2; dj <= 2 && free; ++dj) {
        for (int di = -2; di <= 2 && free; ++di) {
          const int ci = (i + di + cells) % cells, cj = (j + dj + cells) % cells;
          const size_t c = static_cast<size_t>(cj) * cells + ci;
          if (xs[c] < 0) continue;
          double dx = std::abs(xs[c] - x);
          double dy = std::abs(ys[c] - y);
          dx = std::min(dx, 1 - dx);
          dy = std::min(dy, 1 - dy);
          free = dx * dx + dy * dy >= r * r;
        }
      }
      if (!free) continue;
      const size_t c = static_cast<size_t>(j) * cells + i;
      xs[c] = static_cast<float>(x);
      ys[c] = static_cast<float>(y);
      ++accepted;
    }
    benchmark::DoNotOptimize(xs.data());
  }
  state.counters["accepted"] = static_cast<double>(accepted) / state.iterations();
  state.counters["darts_per_s"] = benchmark::Counter(
      static_cast<double>(darts) * state.iterations(), benchmark::Counter::kIsRate);
}

inline void BM_BaselineMemoryCopy(benchmark::State& state) {
  const size_t bytes = size_t{64} << 20;
  std::vector<char> from(bytes, 1), to(bytes);
  for (auto _ : state) {
    std::memcpy(to.data(), from.data(), bytes);
    benchmark::DoNotOptimize(to.data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<int64_t>(bytes) * state.iterations());
}

}  // namespace disktune

#endif  // DISKTUNE_TESTS_BENCH_BASELINES_H_

// placeholder until the verifier lands
#include <benchmark/benchmark.h>
BENCHMARK_MAIN();

// The engine's random streams, in one home: SplitMix64 (Steele, Lea and Flood 2014) for seeds
// and short streams, xoshiro256++ (Blackman and Vigna 2019) for the sampler's darts, and
// std::mt19937_64 for tuning. Each is spelled out (or fixed by the standard, as mt19937_64 is),
// and so are the distributions below, because std::uniform_*_distribution differ between
// standard libraries: a seed must give the same packing everywhere.
#ifndef DISKTUNE_SERVER_ENGINE_BASE_RANDOM_H_
#define DISKTUNE_SERVER_ENGINE_BASE_RANDOM_H_

#include <cstdint>
#include <random>

namespace disktune {

// SplitMix64's increment, the golden ratio in 64 bits.
inline constexpr uint64_t kSplitMix64Gamma = 0x9e3779b97f4a7c15ULL;

// SplitMix64's finaliser: nearby inputs give unrelated outputs.
constexpr uint64_t SplitMix64Mix(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// The first output of a SplitMix64 stream started at x: a seed derived from x.
constexpr uint64_t SplitMix64Hash(uint64_t x) { return SplitMix64Mix(x + kSplitMix64Gamma); }

// The seed of stream k (k = 0, 1, ...) of a family started from `seed`, e.g. one per tile.
constexpr uint64_t DeriveSeed(uint64_t seed, uint64_t k) {
  return SplitMix64Mix(seed + kSplitMix64Gamma * (k + 1));
}

// The SplitMix64 generator.
class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t state) : state_(state) {}
  uint64_t Next() { return SplitMix64Mix(state_ += kSplitMix64Gamma); }
  // Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }

 private:
  uint64_t state_;
};

// xoshiro256++, seeded by SplitMix64: small, fast, of high statistical quality (std::mt19937_64
// cost a fifth of the sampler's time).
class Xoshiro256PlusPlus {
 public:
  explicit Xoshiro256PlusPlus(uint64_t seed) {
    SplitMix64 seeder(seed);
    for (uint64_t& word : s_) word = seeder.Next();
  }
  uint64_t Next() {
    const uint64_t result = Rotl(s_[0] + s_[3], 23) + s_[0];
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }
  // Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  // Uniform in [0, n) (Lemire's multiply-shift; the bias is below 2^-32 for n below 2^32).
  size_t Index(size_t n) {
    return static_cast<size_t>((static_cast<unsigned __int128>(Next()) * n) >> 64);
  }

 private:
  static uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
};

// The tuning phases' generator.
using TuningRng = std::mt19937_64;

// Uniform in [0, 1) with 53 random bits.
inline double UniformUnit(TuningRng& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// Uniform in [lo, hi).
inline double UniformReal(TuningRng& rng, double lo, double hi) {
  return lo + (hi - lo) * UniformUnit(rng);
}

// Uniform in [0, n) for n >= 1 (Lemire's multiply-shift with rejection: exact, no modulo bias).
inline uint64_t UniformIndex(TuningRng& rng, uint64_t n) {
  unsigned __int128 m = static_cast<unsigned __int128>(rng()) * n;
  auto low = static_cast<uint64_t>(m);
  if (low < n) {
    const uint64_t threshold = (0 - n) % n;
    while (low < threshold) {
      m = static_cast<unsigned __int128>(rng()) * n;
      low = static_cast<uint64_t>(m);
    }
  }
  return static_cast<uint64_t>(m >> 64);
}

inline bool UniformBit(TuningRng& rng) { return (rng() >> 63) != 0; }

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_BASE_RANDOM_H_

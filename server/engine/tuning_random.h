// Randomness and the outcome record shared by the density-tuning phases. The generator is
// std::mt19937_64, whose output sequence the standard fixes; the distributions below are spelled
// out because std::uniform_*_distribution differ between standard libraries, and a session seed
// must give the same tuned packing everywhere.
#ifndef DISKTUNE_SERVER_ENGINE_TUNING_RANDOM_H_
#define DISKTUNE_SERVER_ENGINE_TUNING_RANDOM_H_

#include <cstdint>
#include <random>

namespace disktune {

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

// What one attempt of a tuning phase did to the packing. A change (the unit of the tuning speed
// figures) is one disk injected, ejected or moved. An attempt that changes nothing leaves the
// packing exactly as it was.
struct PhaseAttempt {
  bool applied = false;  // the packing changed
  int32_t injected = 0;  // net disks added
  int32_t ejected = 0;   // net disks removed
  int32_t moved = 0;     // disks that took a new position (a replaced disk counts as moved)
  int32_t changes() const { return injected + ejected + moved; }
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_TUNING_RANDOM_H_

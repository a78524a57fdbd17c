// The six density-tuning phases of the paper (sections 2 and 3), by name, behind one interface so
// that the tuner can run any of them one attempt at a time.
#ifndef DISKTUNE_SERVER_ENGINE_TUNING_TUNING_PHASE_H_
#define DISKTUNE_SERVER_ENGINE_TUNING_TUNING_PHASE_H_

#include <array>
#include <memory>
#include <string_view>

#include "absl/status/statusor.h"
#include "server/engine/packing/packing.h"
#include "server/engine/phases/tuning_random.h"

namespace disktune {

// Ordered from the least to the most aggressive in each direction.
enum class TuningPhase {
  kInjectVoidDiameter,
  kInjectNeighborRepeller,
  kInjectCrystalGrowth,
  kEjectVoidDiameter,
  kEjectNeighborAttractor,
  kEjectCrystalGrowth,
};

inline constexpr std::array<TuningPhase, 3> kInjectionPhases = {
    TuningPhase::kInjectVoidDiameter, TuningPhase::kInjectNeighborRepeller,
    TuningPhase::kInjectCrystalGrowth};
inline constexpr std::array<TuningPhase, 3> kEjectionPhases = {TuningPhase::kEjectVoidDiameter,
                                                               TuningPhase::kEjectNeighborAttractor,
                                                               TuningPhase::kEjectCrystalGrowth};

// "inject_void_diameter", "eject_neighbor_attractor", ...
std::string_view PhaseName(TuningPhase phase);
// The inverse of PhaseName; INVALID_ARGUMENT listing the names otherwise.
absl::StatusOr<TuningPhase> ParsePhase(std::string_view name);
inline bool Injects(TuningPhase phase) { return phase <= TuningPhase::kInjectCrystalGrowth; }

// One phase bound to a packing's domain and sizing. Attempt() changes the packing by at most a
// few disks and leaves it conflict-free and maximal.
class PhaseOperation {
 public:
  virtual ~PhaseOperation() = default;
  virtual PhaseAttempt Attempt(Packing& packing, TuningRng& rng) = 0;
  // Phases whose attempt centres on one chosen disk and stays near it (every phase but crystal
  // growth, which grows a front): one attempt on disk p. Tiled runs need it.
  virtual bool local() const = 0;
  virtual PhaseAttempt AttemptAt(Packing& packing, int32_t p, TuningRng& rng) = 0;
  // The weight in (0, 1] with which Attempt takes p, relative to the others (1: uniform choice),
  // when the whole packing has density `density`.
  virtual double SelectionWeight(const Packing& packing, int32_t p, double density) const = 0;
};

// How far from its chosen disk an attempt of a local phase reads the packing and changes it, in
// units of r_max. Writes: the repeller moves neighbours (within 2) inside their voids (3);
// void-diameter ejection may move the chosen disk a into the void of a and a neighbour b, up to
// 4 away when a's own disk is covered. Reads: each void reads the neighbours of its disk, and a new
// centre the disks within r_max of it (5). Tiled runs keep tiles this far apart.
inline constexpr double kLocalWriteReach = 4;
inline constexpr double kLocalReadReach = 5;

// UNIMPLEMENTED for phases this build does not have yet; FAILED_PRECONDITION when the packing
// does not suit the phase (e.g. a torus smaller than 8 r_max).
absl::StatusOr<std::unique_ptr<PhaseOperation>> MakePhaseOperation(TuningPhase phase,
                                                                   const Packing& packing);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_TUNING_TUNING_PHASE_H_

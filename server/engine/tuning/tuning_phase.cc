#include "server/engine/tuning/tuning_phase.h"

#include <string>
#include <type_traits>
#include <utility>

#include "absl/strings/str_cat.h"
#include "server/engine/phases/eject_crystal_growth.h"
#include "server/engine/phases/eject_neighbor_attractor.h"
#include "server/engine/phases/eject_void_diameter.h"
#include "server/engine/phases/inject_crystal_growth.h"
#include "server/engine/phases/inject_neighbor_repeller.h"
#include "server/engine/phases/inject_void_diameter.h"

namespace disktune {
namespace {

constexpr std::array<std::pair<TuningPhase, std::string_view>, 6> kNames = {{
    {TuningPhase::kInjectVoidDiameter, "inject_void_diameter"},
    {TuningPhase::kInjectNeighborRepeller, "inject_neighbor_repeller"},
    {TuningPhase::kInjectCrystalGrowth, "inject_crystal_growth"},
    {TuningPhase::kEjectVoidDiameter, "eject_void_diameter"},
    {TuningPhase::kEjectNeighborAttractor, "eject_neighbor_attractor"},
    {TuningPhase::kEjectCrystalGrowth, "eject_crystal_growth"},
}};

// Adapts a phase class with Attempt(Packing&, TuningRng&) to the interface.
template <typename Phase>
class Adapter final : public PhaseOperation {
  static constexpr bool kLocal = !std::is_same_v<Phase, CrystalGrowthInjection> &&
                                 !std::is_same_v<Phase, CrystalGrowthEjection>;

 public:
  explicit Adapter(Phase phase) : phase_(std::move(phase)) {}
  PhaseAttempt Attempt(Packing& packing, TuningRng& rng) override {
    return phase_.Attempt(packing, rng);
  }
  bool local() const override { return kLocal; }
  double SelectionWeight(const Packing& packing, int32_t p, double density) const override {
    if constexpr (requires { phase_.SelectionWeight(packing, p, density); }) {
      return phase_.SelectionWeight(packing, p, density);
    } else {
      return 1;
    }
  }
  PhaseAttempt AttemptAt(Packing& packing, int32_t p, TuningRng& rng) override {
    if constexpr (kLocal) {
      return phase_.AttemptAt(packing, p, rng);
    } else {
      return {};
    }
  }

 private:
  Phase phase_;
};

template <typename Phase>
absl::StatusOr<std::unique_ptr<PhaseOperation>> Adapt(absl::StatusOr<Phase> phase) {
  if (!phase.ok()) return phase.status();
  return std::make_unique<Adapter<Phase>>(*std::move(phase));
}

}  // namespace

std::string_view PhaseName(TuningPhase phase) {
  for (const auto& [p, name] : kNames) {
    if (p == phase) return name;
  }
  return "unknown";
}

absl::StatusOr<TuningPhase> ParsePhase(std::string_view name) {
  std::string known;
  for (const auto& [p, n] : kNames) {
    if (n == name) return p;
    absl::StrAppend(&known, known.empty() ? "" : ", ", std::string(n));
  }
  return absl::InvalidArgumentError(
      absl::StrCat("unknown tuning phase \"", std::string(name), "\"; use one of: ", known));
}

absl::StatusOr<std::unique_ptr<PhaseOperation>> MakePhaseOperation(TuningPhase phase,
                                                                   const Packing& packing) {
  switch (phase) {
    case TuningPhase::kInjectVoidDiameter:
      return Adapt(VoidDiameterInjection::Create(packing));
    case TuningPhase::kInjectNeighborRepeller:
      return Adapt(NeighborRepellerInjection::Create(packing));
    case TuningPhase::kInjectCrystalGrowth:
      return Adapt(CrystalGrowthInjection::Create(packing));
    case TuningPhase::kEjectVoidDiameter:
      return Adapt(VoidDiameterEjection::Create(packing));
    case TuningPhase::kEjectNeighborAttractor:
      return Adapt(NeighborAttractorEjection::Create(packing));
    case TuningPhase::kEjectCrystalGrowth:
      return Adapt(CrystalGrowthEjection::Create(packing));
    default:
      return absl::UnimplementedError(absl::StrCat(
          "the tuning phase ", std::string(PhaseName(phase)), " is not implemented yet"));
  }
}

}  // namespace disktune

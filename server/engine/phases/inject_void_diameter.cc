#include "server/engine/phases/inject_void_diameter.h"

#include "absl/strings/str_cat.h"
#include "server/engine/base/status_macros.h"

namespace disktune {

absl::StatusOr<VoidDiameterInjection> VoidDiameterInjection::Create(
    const Packing& packing, const VoidDiameterInjectionOptions& options) {
  if (options.max_new_disks < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_new_disks must be >= 1, got ", options.max_new_disks));
  }
  ASSIGN_OR_RETURN(VoidCornerFinder finder,
                   VoidCornerFinder::Create(packing.domain(), packing.max_radius()));
  return VoidDiameterInjection(std::move(finder), options);
}

PhaseAttempt VoidDiameterInjection::Attempt(Packing& packing, TuningRng& rng) {
  if (packing.empty()) return {};
  const auto p = static_cast<int32_t>(UniformIndex(rng, static_cast<uint64_t>(packing.size())));
  return AttemptAt(packing, p, rng);
}

PhaseAttempt VoidDiameterInjection::AttemptAt(Packing& packing, int32_t p, TuningRng& rng) {
  // A pinned disk (boundary-conforming packings) is never replaced.
  if (p < 0 || p >= packing.size() || packing.pinned(p)) return {};
  const int32_t removed[1] = {p};
  finder_.Find(packing, removed, &void_);
  // No corner: p's disk is covered by the others (or only touches them); nothing to inject.
  if (void_.corners.empty()) return {};
  const Domain& domain = packing.domain();
  const bool uniform = packing.sizing().uniform();
  const auto radius_at = [&](Point2 x) { return packing.sizing().Radius(domain.Wrap(x)); };
  // p stays in the packing (ignored) until the void is covered, so that new disks only ever
  // append: undoing is popping them from the end.
  const auto undo = [&] {
    for (auto it = added_.rbegin(); it != added_.rend(); ++it) packing.Remove(*it);
    added_.clear();
    return PhaseAttempt{};
  };
  added_.clear();
  while (!void_.corners.empty()) {
    if (static_cast<int>(added_.size()) >= options_.max_new_disks) return undo();
    const Point2 x = void_.corners[DiameterCorner(void_.corners, uniform, radius_at, rng)];
    const Point2 stored = domain.Wrap(x);
    // The corner test already guarantees this in the local frame; the packing's own test guards
    // the stored (wrapped) position against round-off.
    if (!packing.AcceptsCenter(stored, p)) return undo();
    const int32_t id = packing.Add(stored);
    added_.push_back(id);
    finder_.AddRemaining(&void_, {id, x, packing.radius(id)});
  }
  if (!uniform) {
    // Variable radii: replacing p must raise the density, else the injection failed (paper
    // section 5: one disk that covers every corner is no injection).
    const double rp = packing.radius(p);
    double sum = 0;
    for (const int32_t id : added_) sum += packing.radius(id) * packing.radius(id);
    if (added_.size() < 2 || sum <= rp * rp) return undo();
  }
  packing.Remove(p);
  PhaseAttempt outcome;
  outcome.applied = true;
  outcome.moved = 1;
  outcome.injected = static_cast<int32_t>(added_.size()) - 1;
  added_.clear();
  return outcome;
}

}  // namespace disktune

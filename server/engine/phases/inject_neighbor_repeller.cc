#include "server/engine/phases/inject_neighbor_repeller.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "server/engine/base/status_macros.h"

namespace disktune {

absl::StatusOr<NeighborRepellerInjection> NeighborRepellerInjection::Create(
    const Packing& packing, const NeighborRepellerInjectionOptions& options) {
  if (!(options.loose_preference >= 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("loose_preference must be >= 1, got ", options.loose_preference));
  }
  if (options.max_new_disks < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_new_disks must be >= 1, got ", options.max_new_disks));
  }
  ASSIGN_OR_RETURN(VoidCornerFinder finder,
                   VoidCornerFinder::Create(packing.domain(), packing.max_radius()));
  ASSIGN_OR_RETURN(VoidDiameterInjection fallback, VoidDiameterInjection::Create(packing));
  return NeighborRepellerInjection(std::move(finder), std::move(fallback), options);
}

PhaseAttempt NeighborRepellerInjection::Attempt(Packing& packing, TuningRng& rng) {
  if (packing.empty()) return {};
  auto p = static_cast<int32_t>(UniformIndex(rng, static_cast<uint64_t>(packing.size())));
  // Rejection sampling by weight; weights are relative to the mean crowding, so few draws fail.
  for (int draw = 1; draw < kMaxDraws; ++draw) {
    const double w = SelectionWeight(packing, p, packing.density());
    if (w >= 1 || UniformUnit(rng) < w) break;
    p = static_cast<int32_t>(UniformIndex(rng, static_cast<uint64_t>(packing.size())));
  }
  return AttemptAt(packing, p, rng);
}

double NeighborRepellerInjection::SelectionWeight(const Packing& packing, int32_t p,
                                                  double density) const {
  if (options_.loose_preference == 1) return 1;
  const double r = packing.radius(p);
  int crowding = -1;  // p itself is counted
  packing.ForEachWithin(packing.center(p), 2 * r, [&](int32_t, Vector2) { ++crowding; });
  const int loose = static_cast<int>(std::floor(16 * density)) - 2;
  if (crowding <= loose) return 1;
  return std::pow(options_.loose_preference, loose - crowding);
}

void NeighborRepellerInjection::Undo(Packing& packing) {
  // Added disks are the last ones: removing them from the end changes no other index.
  for (auto it = added_.rbegin(); it != added_.rend(); ++it) packing.Remove(*it);
  added_.clear();
  for (auto it = moves_.rbegin(); it != moves_.rend(); ++it) packing.Move(it->first, it->second);
  moves_.clear();
}

PhaseAttempt NeighborRepellerInjection::AttemptAt(Packing& packing, int32_t p, TuningRng& rng) {
  if (p < 0 || p >= packing.size()) return {};
  const Domain& domain = packing.domain();
  const SizingFunction& sizing = packing.sizing();
  const bool uniform = sizing.uniform();
  const double r = packing.radius(p);
  const Point2 pc = packing.center(p);
  const double density_before = packing.density();
  // Neighbours: circles meeting p's, in a random order.
  neighbours_.clear();
  packing.ForEachWithin(pc, (r + packing.max_radius()) * (1 + kEps), [&](int32_t j, Vector2 d) {
    const double reach = (r + packing.radius(j)) * (1 + kEps);
    // Pinned disks are not pushed; they stay as obstacles.
    if (j != p && !packing.pinned(j) && SquaredLength(d) < reach * reach) {
      neighbours_.push_back(j);
    }
  });
  std::sort(neighbours_.begin(), neighbours_.end());  // independent of the grid's order
  for (size_t k = neighbours_.size(); k > 1; --k) {
    std::swap(neighbours_[k - 1], neighbours_[UniformIndex(rng, k)]);
  }
  const auto radius_at = [&](Point2 x) { return uniform ? r : sizing.Radius(domain.Wrap(x)); };
  // The power distance w(c, p) = |c - p|^2 - r(c)^2 (paper section 5; uniform radii: the farthest
  // corner, as r(c) is the same everywhere).
  const auto power_from = [&](Point2 c, Point2 p_local) {
    const double d2 = SquaredDistance(c, p_local);
    if (uniform) return d2;
    const double rc = radius_at(c);
    return d2 - rc * rc;
  };
  moves_.clear();
  added_.clear();
  for (const int32_t q : neighbours_) {
    const int32_t removed[1] = {q};
    finder_.Find(packing, removed, &void_);
    // No corner: q's disk is covered by others; there is nowhere to push it.
    if (void_.corners.empty()) continue;
    const Point2 p_local = finder_.ToLocal(void_.reference, pc);
    int far = 0;
    double far_power = power_from(void_.corners[0], p_local);
    for (int k = 1; k < static_cast<int>(void_.corners.size()); ++k) {
      const double w = power_from(void_.corners[k], p_local);
      if (w > far_power) far = k, far_power = w;
    }
    const Point2 x = void_.corners[far];
    const double rq = packing.radius(q);
    // Already there (a pinned disk): no move.
    if (SquaredDistance(x, void_.removed[0].center) <= (rq * kEps) * (rq * kEps)) continue;
    const Point2 stored = domain.Wrap(x);
    if (!packing.AcceptsCenter(stored, q)) continue;  // round-off of the wrapped position
    moves_.emplace_back(q, packing.center(q));
    packing.Move(q, stored);
    // The corners left of q's old void, with q's new disk (its own radius) among the remaining:
    // the gap.
    finder_.AddRemaining(&void_, {q, x, packing.radius(q)});
    if (void_.corners.empty()) {
      // Variable radii: a move that opened no gap stays only if it lowered no density (a smaller
      // disk at x), so that the attempt never lowers it.
      if (!uniform && packing.radius(q) < rq) {
        packing.Move(q, moves_.back().second);
        moves_.pop_back();
      }
      continue;
    }
    while (!void_.corners.empty()) {
      if (static_cast<int>(added_.size()) >= options_.max_new_disks) {
        Undo(packing);
        return {};
      }
      const Point2 c = void_.corners[DiameterCorner(void_.corners, uniform, radius_at, rng)];
      const Point2 c_stored = domain.Wrap(c);
      if (!packing.AcceptsCenter(c_stored)) {
        Undo(packing);
        return {};
      }
      const int32_t id = packing.Add(c_stored);
      added_.push_back(id);
      finder_.AddRemaining(&void_, {id, c, packing.radius(id)});
    }
    // Variable radii: the moved disk may have shrunk by more than the new disks add.
    if (!uniform && packing.density() <= density_before) {
      Undo(packing);
      return {};
    }
    PhaseAttempt outcome;
    outcome.applied = true;
    outcome.moved = static_cast<int32_t>(moves_.size());
    outcome.injected = static_cast<int32_t>(added_.size());
    moves_.clear();
    added_.clear();
    return outcome;
  }
  // No gap anywhere: fall back to phase I on p.
  const auto kept = static_cast<int32_t>(moves_.size());
  if (!options_.keep_moves_without_gap) Undo(packing);
  moves_.clear();
  PhaseAttempt outcome = fallback_.AttemptAt(packing, p, rng);
  if (options_.keep_moves_without_gap && kept > 0) {
    outcome.applied = true;
    outcome.moved += kept;
  }
  return outcome;
}

}  // namespace disktune

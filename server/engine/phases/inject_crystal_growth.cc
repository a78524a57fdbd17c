#include "server/engine/phases/inject_crystal_growth.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "absl/strings/str_cat.h"
#include "server/engine/base/status_macros.h"
#include "server/engine/geometry/circle_crossing.h"

namespace disktune {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

absl::StatusOr<CrystalGrowthInjection> CrystalGrowthInjection::Create(
    const Packing& packing, const CrystalGrowthInjectionOptions& options) {
  if (options.max_new_disks < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_new_disks must be >= 1, got ", options.max_new_disks));
  }
  if (!(options.void_injection_share >= 0 && options.void_injection_share < 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("void_injection_share must be in [0, 1), got ", options.void_injection_share));
  }
  if (!(options.attractor_pair_ratio >= 1 && options.attractor_pair_ratio <= 2)) {
    return absl::InvalidArgumentError(
        absl::StrCat("attractor_pair_ratio must be in [1, 2], got ", options.attractor_pair_ratio));
  }
  if (options.max_stale_attractors < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_stale_attractors must be >= 1, got ", options.max_stale_attractors));
  }
  if (!packing.sizing().uniform()) {
    return absl::FailedPreconditionError(
        "crystal-growth injection needs a uniform sizing function (its crystal is a lattice of "
        "side r); use void-diameter injection for variable radii");
  }
  ASSIGN_OR_RETURN(VoidCornerFinder finder,
                   VoidCornerFinder::Create(packing.domain(), packing.max_radius()));
  ASSIGN_OR_RETURN(VoidDiameterInjection void_injection, VoidDiameterInjection::Create(packing));
  return CrystalGrowthInjection(std::move(finder), std::move(void_injection), options);
}

bool CrystalGrowthInjection::IsFrozen(const Packing& packing, int32_t i) const {
  // NaN never compares equal: mobile.
  return i >= 0 && static_cast<size_t>(i) < frozen_at_.size() && frozen_at_[i] == packing.center(i);
}

int64_t CrystalGrowthInjection::FrozenCount(const Packing& packing) const {
  int64_t n = 0;
  for (int32_t i = 0; i < packing.size(); ++i) n += IsFrozen(packing, i) ? 1 : 0;
  return n;
}

void CrystalGrowthInjection::Sync(const Packing& packing) {
  if (frozen_at_.size() != static_cast<size_t>(packing.size())) {
    frozen_at_.resize(static_cast<size_t>(packing.size()), Point2{kNaN, kNaN});
  }
}

void CrystalGrowthInjection::Freeze(const Packing& packing, int32_t i) {
  frozen_at_[i] = packing.center(i);
}

void CrystalGrowthInjection::AddAttractors(const Packing& packing, int32_t i) {
  const Domain& domain = packing.domain();
  const double r = packing.radius(i);
  const double strict2 = r * (1 - kEps) * r * (1 - kEps);
  const Point2 c = packing.center(i);
  Point2 found[32];
  int n = 0;
  const double pair = options_.attractor_pair_ratio * r;
  packing.ForEachWithin(c, pair, [&](int32_t j, Vector2 d) {
    if (j == i || n + 2 > 32 || !IsFrozen(packing, j)) return;
    n += EqualCircleCrossings(c, d, r, found + n);
  });
  for (int k = 0; k < n; ++k) {
    const Point2 x = domain.Wrap(found[k]);
    if (!domain.periodic() && !domain.Contains(x)) continue;
    bool inside_frozen = false;
    packing.ForEachWithin(x, r, [&](int32_t j, Vector2 d) {
      if (!inside_frozen && SquaredLength(d) < strict2 && IsFrozen(packing, j)) {
        inside_frozen = true;
      }
    });
    if (!inside_frozen) attractors_.push_back(x);
  }
}

bool CrystalGrowthInjection::MoveTo(Packing& packing, int32_t* m, Point2 a,
                                    std::vector<int32_t*> tracked, TuningRng& rng,
                                    PhaseAttempt* outcome) {
  const Domain& domain = packing.domain();
  const double r = packing.radius(*m);
  const double strict2 = r * (1 - kEps) * r * (1 - kEps);
  // S: the moving disk and every disk a is strictly inside (to be deleted).
  set_.clear();
  set_.push_back(*m);
  bool blocked = false;
  packing.ForEachWithin(a, r, [&](int32_t j, Vector2 d) {
    if (j == *m || SquaredLength(d) >= strict2) return;
    if (IsFrozen(packing, j) || packing.pinned(j)) blocked = true;  // neither may be deleted
    set_.push_back(j);
  });
  if (blocked) return false;
  for (const int32_t* t : tracked) {
    if (std::find(set_.begin(), set_.end(), *t) != set_.end()) return false;
  }
  // The void of S with the moved disk among the remaining: what the refill must cover.
  finder_.Find(packing, set_, &void_);
  const Point2 a_local = finder_.ToLocal(void_.reference, a);
  finder_.AddRemaining(&void_, {*m, a_local, r});
  const auto radius_at = [r](Point2) { return r; };
  const auto in_set = [&](int32_t j) {
    return std::find(set_.begin(), set_.end(), j) != set_.end();
  };
  // New disks only append while S is still in the packing, so undoing is popping them.
  added_.clear();
  const auto undo = [&] {
    for (auto it = added_.rbegin(); it != added_.rend(); ++it) packing.Remove(*it);
    added_.clear();
    return false;
  };
  while (!void_.corners.empty()) {
    if (static_cast<int>(added_.size()) >= options_.max_new_disks) return undo();
    const Point2 x = void_.corners[DiameterCorner(void_.corners, true, radius_at, rng)];
    const Point2 stored = domain.Wrap(x);
    // A corner lies strictly inside no disk outside S in the local frame; this guards the wrapped
    // position against round-off.
    bool accepted = true;
    packing.ForEachWithin(stored, r, [&](int32_t j, Vector2 d) {
      if (accepted && SquaredLength(d) < strict2 && !in_set(j)) accepted = false;
    });
    if (!accepted) return undo();
    const int32_t id = packing.Add(stored);
    added_.push_back(id);
    finder_.AddRemaining(&void_, {id, x, r});
  }
  Sync(packing);  // the new disks are mobile
  packing.Move(*m, a);
  // Swap-removal in descending index order: each removed index is then the largest left in S, so
  // the disk that takes its place is never in S.
  std::sort(set_.begin() + 1, set_.end(), std::greater<>());
  for (size_t k = 1; k < set_.size(); ++k) {
    const int32_t i = set_[k];
    const auto last = static_cast<int32_t>(packing.size() - 1);
    frozen_at_[i] = frozen_at_[last];
    frozen_at_.pop_back();
    packing.Remove(i);
    if (*m == last) *m = i;
    for (int32_t* t : tracked) {
      if (*t == last) *t = i;
    }
  }
  outcome->applied = true;
  outcome->moved += 1;
  outcome->injected += static_cast<int32_t>(added_.size());
  outcome->ejected += static_cast<int32_t>(set_.size() - 1);
  added_.clear();
  return true;
}

PhaseAttempt CrystalGrowthInjection::Grow(Packing& packing, TuningRng& rng) {
  const double r = packing.max_radius();
  const double strict2 = r * (1 - kEps) * r * (1 - kEps);
  const double merge2 = r * kEps * r * kEps;
  for (int tries = 0; tries < options_.max_stale_attractors && !attractors_.empty(); ++tries) {
    const size_t k = UniformIndex(rng, attractors_.size());
    const Point2 a = attractors_[k];
    attractors_[k] = attractors_.back();
    attractors_.pop_back();
    // Stale when a frozen disk now holds it; else the nearest mobile disk covering it moves.
    bool stale = false;
    int32_t m = -1;
    double best = std::numeric_limits<double>::infinity();
    packing.ForEachWithin(a, r * (1 + kEps), [&](int32_t j, Vector2 d) {
      const double d2 = SquaredLength(d);
      if (IsFrozen(packing, j)) {
        if (d2 < strict2) stale = true;
      } else if (d2 < best && !packing.pinned(j)) {  // a pinned disk never moves
        best = d2;
        m = j;
      }
    });
    if (stale || m < 0) continue;
    PhaseAttempt outcome;
    if (best > merge2 && !MoveTo(packing, &m, a, {}, rng, &outcome)) continue;
    Freeze(packing, m);
    AddAttractors(packing, m);
    return outcome;
  }
  return {};
}

PhaseAttempt CrystalGrowthInjection::Nucleate(Packing& packing, TuningRng& rng) {
  const Domain& domain = packing.domain();
  const double r = packing.max_radius();
  for (int tries = 0; tries < options_.max_stale_attractors; ++tries) {
    auto s = static_cast<int32_t>(UniformIndex(rng, static_cast<uint64_t>(packing.size())));
    if (IsFrozen(packing, s) || packing.pinned(s)) continue;  // no crystal from the boundary
    // The nearest mobile neighbour moves onto s's circle: the nucleus is a pair r apart.
    int32_t t = -1;
    Vector2 dt{0, 0};
    double best = std::numeric_limits<double>::infinity();
    packing.ForEachWithin(packing.center(s), 2 * r, [&](int32_t j, Vector2 d) {
      const double d2 = SquaredLength(d);
      if (j != s && d2 > 0 && d2 < best && !IsFrozen(packing, j) && !packing.pinned(j)) {
        best = d2, t = j, dt = d;
      }
    });
    if (t < 0) continue;
    const Point2 a = domain.Wrap(packing.center(s) + (r / std::sqrt(best)) * dt);
    if (!domain.periodic() && !domain.Contains(a)) continue;
    PhaseAttempt outcome;
    if (!MoveTo(packing, &t, a, {&s}, rng, &outcome)) continue;
    Freeze(packing, s);
    Freeze(packing, t);
    AddAttractors(packing, t);
    return outcome;
  }
  return {};
}

PhaseAttempt CrystalGrowthInjection::MoveAsVoidInjection(Packing& packing, TuningRng& rng) {
  const auto p = static_cast<int32_t>(UniformIndex(rng, static_cast<uint64_t>(packing.size())));
  if (IsFrozen(packing, p)) return {};
  // Phase I appends its new (mobile) disks and then swap-removes p, so p's index ends up holding
  // a new disk or p itself: neither is frozen, and Sync only has to match the size.
  const PhaseAttempt outcome = void_injection_.AttemptAt(packing, p, rng);
  Sync(packing);
  return outcome;
}

PhaseAttempt CrystalGrowthInjection::Attempt(Packing& packing, TuningRng& rng) {
  Sync(packing);
  if (packing.empty()) return {};
  if (attractors_.empty()) return Nucleate(packing, rng);
  if (options_.void_injection_share > 0 && UniformUnit(rng) < options_.void_injection_share) {
    return MoveAsVoidInjection(packing, rng);
  }
  return Grow(packing, rng);
}

}  // namespace disktune

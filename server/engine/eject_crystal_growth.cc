#include "server/engine/eject_crystal_growth.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "server/engine/inject_void_diameter.h"
#include "server/engine/status_macros.h"

namespace disktune {
namespace {

// Lattice distances are kept within this relative slack (round-off of crossings).
constexpr double kLatticeSlack = 1e-6;

int64_t AttractorCells(const Domain& domain, double side) {
  const Box2& box = domain.bounding_box();
  return static_cast<int64_t>(std::min(box.width() * box.height() / (side * side) + 1, 4.0e6));
}

}  // namespace

absl::StatusOr<CrystalGrowthEjection> CrystalGrowthEjection::Create(
    const Packing& packing, const CrystalGrowthEjectionOptions& options) {
  if (!packing.sizing().uniform()) {
    return absl::FailedPreconditionError(
        "crystal-growth ejection needs uniform radii (its lattice has one side, sqrt(3) r)");
  }
  if (!(options.attractor_pick_fraction >= 0 && options.attractor_pick_fraction <= 1) ||
      options.max_new_disks < 1 || options.max_net_injected < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "attractor_pick_fraction must be in [0, 1], max_new_disks >= 1 and max_net_injected >= 0; "
        "got ",
        options.attractor_pick_fraction, ", ", options.max_new_disks, ", ",
        options.max_net_injected));
  }
  ASSIGN_OR_RETURN(VoidCornerFinder finder,
                   VoidCornerFinder::Create(packing.domain(), packing.max_radius()));
  ASSIGN_OR_RETURN(NeighborAttractorEjection attractor, NeighborAttractorEjection::Create(packing));
  return CrystalGrowthEjection(std::move(finder), std::move(attractor), packing, options);
}

CrystalGrowthEjection::CrystalGrowthEjection(VoidCornerFinder finder,
                                             NeighborAttractorEjection attractor,
                                             const Packing& packing,
                                             const CrystalGrowthEjectionOptions& options)
    : finder_(std::move(finder)),
      attractor_(std::move(attractor)),
      options_(options),
      r_(packing.max_radius()),
      dilated_(std::sqrt(3.0) * packing.max_radius()),
      attractor_grid_(packing.domain().bounding_box(), std::sqrt(3.0) * packing.max_radius(),
                      packing.domain().periodic(),
                      AttractorCells(packing.domain(), std::sqrt(3.0) * packing.max_radius())) {}

int64_t CrystalGrowthEjection::frozen_count() const { return frozen_count_; }

void CrystalGrowthEjection::Sync(const Packing& packing) {
  if (static_cast<int64_t>(frozen_.size()) == packing.size()) return;
  frozen_.assign(static_cast<size_t>(packing.size()), 0);
  frozen_count_ = 0;
  while (!attractors_.empty()) RemoveAttractor(static_cast<int32_t>(attractors_.size()) - 1);
}

void CrystalGrowthEjection::RemoveDisk(Packing& packing, int32_t i) {
  frozen_count_ -= frozen_[i];
  frozen_[i] = frozen_.back();
  frozen_.pop_back();
  packing.Remove(i);
}

void CrystalGrowthEjection::AddAttractor(Point2 a) {
  // One attractor per lattice site.
  bool known = false;
  const double merge = r_ * kLatticeSlack;
  attractor_grid_.ForEachCandidate(a, merge, [&](int32_t k) {
    if (!known) known = finder_.domain().SquaredDistance(a, attractors_[k]) <= merge * merge;
  });
  if (known) return;
  attractors_.push_back(a);
  attractor_grid_.Insert(static_cast<int32_t>(attractors_.size()) - 1, a);
}

void CrystalGrowthEjection::RemoveAttractor(int32_t k) {
  const auto last = static_cast<int32_t>(attractors_.size()) - 1;
  attractor_grid_.Erase(k, attractors_[k]);
  if (k != last) {
    attractor_grid_.Erase(last, attractors_[last]);
    attractors_[k] = attractors_[last];
    attractor_grid_.Insert(k, attractors_[k]);
  }
  attractors_.pop_back();
}

bool CrystalGrowthEjection::FarFromCrystal(const Packing& packing, Point2 x, int32_t self) const {
  bool far = true;
  const double reach = dilated_ * (1 - kLatticeSlack);
  packing.ForEachWithin(x, reach, [&](int32_t j, Vector2) {
    if (j != self && frozen_[j]) far = false;
  });
  return far;
}

void CrystalGrowthEjection::AddAttractorsAround(const Packing& packing, int32_t q) {
  const Domain& domain = packing.domain();
  const Point2 c = packing.center(q);
  packing.ForEachWithin(c, 2 * dilated_ * (1 + kLatticeSlack), [&](int32_t j, Vector2 d) {
    if (j == q || !frozen_[j]) return;
    const double d2 = SquaredLength(d);
    if (d2 == 0) return;
    const double dist = std::sqrt(d2);
    const double h2 = dilated_ * dilated_ - d2 / 4;
    const Vector2 u = (1 / dist) * d;
    const Vector2 perp{-u.y, u.x};
    const double h = std::sqrt(std::max(h2, 0.0));
    for (const double s : {h, -h}) {
      const Point2 x = domain.Wrap(c + 0.5 * d + s * perp);
      if (!domain.periodic() && !domain.Contains(x)) continue;
      if (FarFromCrystal(packing, x, -1)) AddAttractor(x);
      if (h == 0) break;
    }
  });
}

bool CrystalGrowthEjection::Attach(Packing& packing, int32_t q, Point2 a, TuningRng& rng,
                                   PhaseAttempt* outcome) {
  const Domain& domain = packing.domain();
  if (!domain.periodic() && !domain.Contains(a)) return false;
  if (!FarFromCrystal(packing, a, q)) return false;
  // q and the mobile disks that would hold a strictly inside.
  set_.clear();
  set_.push_back(q);
  bool blocked = false;
  packing.ForEachWithin(a, r_, [&](int32_t j, Vector2 d) {
    if (j == q) return;
    const double rj = r_ * (1 - kEps);
    if (SquaredLength(d) >= rj * rj) return;
    if (frozen_[j]) blocked = true;
    set_.push_back(j);
  });
  if (blocked) return false;
  // The void they leave, with q at a, refilled at its corners (as void-diameter injection does),
  // all in q's local frame before anything changes.
  finder_.Find(packing, set_, &void_);
  const Point2 a_local = finder_.ToLocal(void_.reference, a);
  finder_.AddRemaining(&void_, {-1, a_local, r_});
  injected_.clear();
  const auto radius_at = [&](Point2) { return r_; };
  const int budget = std::min<int>(options_.max_new_disks,
                                   static_cast<int>(set_.size()) - 1 + options_.max_net_injected);
  while (!void_.corners.empty()) {
    if (static_cast<int>(injected_.size()) >= budget) return false;
    const Point2 x = void_.corners[DiameterCorner(void_.corners, true, radius_at, rng)];
    const Point2 stored = domain.Wrap(x);
    // Against the disks that stay (the local corner test covers the new ones).
    bool ok = true;
    packing.ForEachWithin(stored, r_, [&](int32_t j, Vector2 d) {
      if (!ok || std::find(set_.begin(), set_.end(), j) != set_.end()) return;
      const double rj = r_ * (1 - kEps);
      if (SquaredLength(d) < rj * rj) ok = false;
    });
    if (!ok) return false;
    injected_.push_back(stored);
    finder_.AddRemaining(&void_, {-1, x, r_});
  }
  // Apply: q to a, the displaced disks out (highest index first, following q's index), the new in.
  packing.Move(q, a);
  std::vector<int32_t> removed(set_.begin() + 1, set_.end());
  std::sort(removed.rbegin(), removed.rend());
  for (const int32_t i : removed) {
    if (q == static_cast<int32_t>(packing.size()) - 1) q = i;
    RemoveDisk(packing, i);
  }
  for (const Point2& x : injected_) {
    packing.Add(x);
    frozen_.push_back(0);
  }
  frozen_[q] = 1;
  ++frozen_count_;
  // a is occupied now; its neighbours on the lattice become attractors.
  int32_t occupied = -1;
  attractor_grid_.ForEachCandidate(a, r_ * kLatticeSlack, [&](int32_t m) {
    if (domain.SquaredDistance(a, attractors_[m]) <= r_ * r_ * kLatticeSlack * kLatticeSlack) {
      occupied = m;
    }
  });
  if (occupied >= 0) RemoveAttractor(occupied);
  AddAttractorsAround(packing, q);
  const auto net = static_cast<int32_t>(removed.size()) - static_cast<int32_t>(injected_.size());
  outcome->applied = true;
  outcome->moved = 1;
  outcome->ejected = std::max(net, 0);
  outcome->injected = std::max(-net, 0);
  return true;
}

PhaseAttempt CrystalGrowthEjection::Seed(Packing& packing, TuningRng& rng) {
  const auto a = static_cast<int32_t>(UniformIndex(rng, static_cast<uint64_t>(packing.size())));
  // The neighbour whose distance is nearest sqrt(3) r, within r of a's dilated circle.
  int32_t b = -1;
  Vector2 ab;
  double best = r_;
  packing.ForEachWithin(packing.center(a), dilated_ + r_, [&](int32_t j, Vector2 d) {
    if (j == a || frozen_[j]) return;
    const double miss = std::abs(Length(d) - dilated_);
    if (miss < best) best = miss, b = j, ab = d;
  });
  if (b < 0) return {};
  const Point2 target = packing.domain().Wrap(packing.center(a) + (dilated_ / Length(ab)) * ab);
  frozen_[a] = 1;
  ++frozen_count_;
  PhaseAttempt outcome;
  if (Attach(packing, b, target, rng, &outcome)) return outcome;
  // Attach changed nothing: a keeps its index.
  frozen_[a] = 0;
  --frozen_count_;
  return {};
}

PhaseAttempt CrystalGrowthEjection::Attempt(Packing& packing, TuningRng& rng) {
  if (packing.size() < 3) return {};
  Sync(packing);
  if (attractors_.empty()) {
    if (frozen_count_ > 0) {
      // A crystal whose front is used up: start another one elsewhere.
      std::fill(frozen_.begin(), frozen_.end(), 0);
      frozen_count_ = 0;
    }
    return Seed(packing, rng);
  }
  PhaseAttempt outcome;
  if (UniformUnit(rng) < options_.attractor_pick_fraction) {
    // Aim at the front: a random attractor and the nearest mobile disk that covers it.
    const auto k = static_cast<int32_t>(UniformIndex(rng, attractors_.size()));
    const Point2 a = attractors_[k];
    int32_t q = -1;
    double best = r_ * r_;
    packing.ForEachWithin(a, r_, [&](int32_t j, Vector2 d) {
      const double d2 = SquaredLength(d);
      if (!frozen_[j] && d2 <= best) best = d2, q = j;
    });
    if (q >= 0 && Attach(packing, q, a, rng, &outcome)) return outcome;
    // Not attachable (held by the crystal, or the void too costly to refill): forget it unless
    // only the refill failed and a later disk may do better.
    if (!FarFromCrystal(packing, a, -1)) RemoveAttractor(k);
    return outcome;
  }
  const auto q = static_cast<int32_t>(UniformIndex(rng, static_cast<uint64_t>(packing.size())));
  if (frozen_[q]) return {};
  // The closest attractor q covers.
  int32_t k = -1;
  double best = r_ * r_ * (1 + 2 * kEps);
  attractor_grid_.ForEachCandidate(packing.center(q), r_, [&](int32_t m) {
    const double d2 = packing.domain().SquaredDistance(packing.center(q), attractors_[m]);
    if (d2 <= best) best = d2, k = m;
  });
  if (k >= 0) {
    const Point2 a = attractors_[k];
    if (Attach(packing, q, a, rng, &outcome)) return outcome;
    if (!FarFromCrystal(packing, a, -1)) RemoveAttractor(k);
  }
  // Otherwise an attractor ejection around q that keeps neighbours off the crystal.
  const int64_t before = packing.size();
  const AttractorConstraints constraints{frozen_, dilated_};
  outcome = attractor_.AttemptAt(packing, q, rng, &constraints);
  if (packing.size() < before) {
    // AttemptAt ejected q by swap-remove: mirror it.
    frozen_count_ -= frozen_[q];
    frozen_[q] = frozen_.back();
    frozen_.pop_back();
  }
  return outcome;
}

}  // namespace disktune

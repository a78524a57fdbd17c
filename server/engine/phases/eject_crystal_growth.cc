#include "server/engine/phases/eject_crystal_growth.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <utility>

#include "absl/strings/str_cat.h"
#include "server/engine/base/status_macros.h"
#include "server/engine/geometry/circle_crossing.h"

namespace disktune {
namespace {

// Lattice distances are kept within this relative slack (round-off of positions built from
// positions).
constexpr double kLatticeSlack = 1e-6;
// A new or moved centre keeps this much more than r (1 - eps) from every other centre, and a
// covering disk holds corners this much inside r, so that the verifier's eps predicates pass
// after wrapping and round-off.
constexpr double kClearShrink = 1 - kEps / 2;
constexpr double kCoverShrink = 1 - 4 * kEps;

// A corner that lies on the circles of remaining disks (within r kNearCover) whose centres surround
// it (no half-plane of directions free) is a point of the void only, not an area: each disk holds
// the open half-plane of directions towards its centre. The lattice needs this: the centre of
// each lattice triangle lies exactly r from its three corners, so the strict corner test would
// keep it open forever. kNearCover is far below the verifier's eps and far above the round-off of
// lattice positions built from positions.
constexpr double kNearCover = 1e-10;

bool SurroundedPoint(Point2 c, const std::vector<LocalDisk>& remaining) {
  double angles[16];
  int n = 0;
  for (const LocalDisk& d : remaining) {
    const double reach = d.radius * (1 + kNearCover);
    const Vector2 v = d.center - c;
    if (SquaredLength(v) > reach * reach) continue;
    if (n == 16) break;
    angles[n++] = std::atan2(v.y, v.x);
  }
  if (n < 3) return false;
  std::sort(angles, angles + n);
  double gap = angles[0] + 2 * std::numbers::pi - angles[n - 1];
  for (int k = 1; k < n; ++k) gap = std::max(gap, angles[k] - angles[k - 1]);
  return gap < std::numbers::pi - 1e-6;
}

// Drops the corners that are surrounded points (see SurroundedPoint).
void DropNearlyCovered(LocalVoid* v) {
  std::erase_if(v->corners, [&](Point2 c) { return SurroundedPoint(c, v->remaining); });
}

int64_t SiteCells(const Domain& domain, double side) {
  const Box2& box = domain.bounding_box();
  return static_cast<int64_t>(std::min(box.width() * box.height() / (side * side) + 1, 4.0e6));
}

Vector2 LatticeStep(double side, double angle, int k) {
  const double t = angle + k * (std::numbers::pi / 3);
  return {side * std::cos(t), side * std::sin(t)};
}

// The sparsest maximal lattice of rows that a torus of side `side` holds a whole number of times:
// n_x disks a row (spacing b = side / n_x), n_y rows (height h = side / n_y, n_y even so that the
// half-shifted rows close), every triangle's circumradius (b^2 / 4 + h^2) / (2 h) at most r (with
// a margin far below the verifier's eps). Basis a1 = (b, 0), a2 = (b / 2, h). False when none
// fits (a torus under a few r).
bool CommensurateLattice(double side, double r, Vector2* a1, Vector2* a2) {
  const double limit = r * (1 - 64 * kEps);
  int64_t best = std::numeric_limits<int64_t>::max();
  const int nx_lo = static_cast<int>(std::floor(side / (2 * r))) + 1;
  const int nx_hi = static_cast<int>(std::ceil(side / (std::sqrt(3.0) * r))) + 8;
  for (int nx = std::max(nx_lo, 3); nx <= nx_hi; ++nx) {
    const double b = side / nx;
    const double q = limit * limit - b * b / 4;
    if (q <= 0) continue;
    // (b^2 / 4 + h^2) / (2 h) <= limit  <=>  h <= limit + sqrt(limit^2 - b^2 / 4).
    const double h_max = limit + std::sqrt(q);
    auto ny = static_cast<int>(std::ceil(side / h_max));
    ny += ny % 2;
    for (; ny <= 4 * nx + 4; ny += 2) {
      const double h = side / ny;
      if ((b * b / 4 + h * h) / (2 * h) <= limit) break;
    }
    if (ny < 4 || static_cast<int64_t>(nx) * ny >= best) continue;
    best = static_cast<int64_t>(nx) * ny;
    *a1 = {b, 0};
    *a2 = {b / 2, side / ny};
  }
  return best != std::numeric_limits<int64_t>::max();
}

}  // namespace

absl::StatusOr<CrystalGrowthEjection> CrystalGrowthEjection::Create(
    const Packing& packing, const CrystalGrowthEjectionOptions& options) {
  if (!packing.sizing().uniform()) {
    return absl::FailedPreconditionError(
        "crystal-growth ejection needs uniform radii (its lattice has one side, sqrt(3) r)");
  }
  if (!(options.attractor_share >= 0 && options.attractor_share < 1) || options.max_enlisted < 0 ||
      options.max_site_failures < 1 || options.site_draws < 1 || options.max_new_disks < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "attractor_share must be in [0, 1), max_enlisted >= 0, max_site_failures >= 1, "
        "site_draws >= 1 and max_new_disks >= 1; got ",
        options.attractor_share, ", ", options.max_enlisted, ", ", options.max_site_failures, ", ",
        options.site_draws, ", ", options.max_new_disks));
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
      lattice_(std::sqrt(3.0) * packing.max_radius()),
      site_grid_(packing.domain().bounding_box(), std::sqrt(3.0) * packing.max_radius(),
                 packing.domain().periodic(),
                 SiteCells(packing.domain(), std::sqrt(3.0) * packing.max_radius())) {
  Vector2 a1, a2;
  if (options_.commensurate_lattice && packing.domain().periodic() &&
      CommensurateLattice(packing.domain().side(), r_, &a1, &a2)) {
    commensurate_ = true;
    const Vector2 steps[6] = {a1, a2, a2 - a1, -1.0 * a1, -1.0 * a2, a1 - a2};
    std::copy(std::begin(steps), std::end(steps), steps_);
    // Sites are kept apart by the shortest lattice distance.
    lattice_ = std::min(std::sqrt(SquaredLength(a1)), std::sqrt(SquaredLength(a2)));
  }
}

Vector2 CrystalGrowthEjection::Step(double angle, int k) const {
  return commensurate_ ? steps_[k] : LatticeStep(std::sqrt(3.0) * r_, angle, k);
}

void CrystalGrowthEjection::Sync(const Packing& packing) {
  if (static_cast<int64_t>(frozen_.size()) == packing.size()) return;
  const auto n = static_cast<size_t>(packing.size());
  frozen_.assign(n, 0);
  frozen_at_.assign(n, Point2{});
  angle_.assign(n, 0);
  frozen_count_ = 0;
  while (!sites_.empty()) EraseSite(static_cast<int32_t>(sites_.size()) - 1);
  resting_.clear();
  grown_since_retry_ = 0;
  has_lattice_ = false;
}

bool CrystalGrowthEjection::IsFrozen(const Packing& packing, int32_t i) const {
  // Another phase may have moved the disk without changing the count: then it is mobile.
  return frozen_[i] != 0 && frozen_at_[i] == packing.center(i);
}

void CrystalGrowthEjection::Freeze(const Packing& packing, int32_t i, double angle) {
  frozen_count_ += frozen_[i] ? 0 : 1;
  frozen_[i] = 1;
  frozen_at_[i] = packing.center(i);
  angle_[i] = angle;
}

void CrystalGrowthEjection::RemoveDisk(Packing& packing, int32_t i) {
  frozen_count_ -= frozen_[i];
  frozen_[i] = frozen_.back();
  frozen_at_[i] = frozen_at_.back();
  angle_[i] = angle_.back();
  frozen_.pop_back();
  frozen_at_.pop_back();
  angle_.pop_back();
  packing.Remove(i);
}

bool CrystalGrowthEjection::SiteFree(const Packing& packing, Point2 x) const {
  bool free = true;
  const double reach = lattice_ * (1 - kLatticeSlack);
  packing.ForEachWithin(x, reach, [&](int32_t j, Vector2 d) {
    if (free && SquaredLength(d) < reach * reach && IsFrozen(packing, j)) free = false;
  });
  return free;
}

int CrystalGrowthEjection::FrozenNeighbours(const Packing& packing, Point2 x) const {
  int n = 0;
  packing.ForEachWithin(x, lattice_ * (1 + kLatticeSlack),
                        [&](int32_t j, Vector2) { n += IsFrozen(packing, j) ? 1 : 0; });
  return n;
}

void CrystalGrowthEjection::EraseSite(int32_t k) {
  const auto last = static_cast<int32_t>(sites_.size()) - 1;
  site_grid_.Erase(k, sites_[k].position);
  if (k != last) {
    site_grid_.Erase(last, sites_[last].position);
    sites_[k] = sites_[last];
    site_grid_.Insert(k, sites_[k].position);
  }
  sites_.pop_back();
}

void CrystalGrowthEjection::AddSitesAround(const Packing& packing, int32_t i) {
  const Domain& domain = packing.domain();
  const double merge = r_ * kLatticeSlack;
  for (int k = 0; k < 6; ++k) {
    const Point2 x = domain.Wrap(packing.center(i) + Step(angle_[i], k));
    if (!domain.periodic() && !domain.Contains(x)) continue;
    if (!SiteFree(packing, x)) continue;
    bool known = false;
    site_grid_.ForEachCandidate(x, merge, [&](int32_t m) {
      if (!known) known = domain.SquaredDistance(x, sites_[m].position) <= merge * merge;
    });
    if (known) continue;
    sites_.push_back({x, angle_[i], 0});
    site_grid_.Insert(static_cast<int32_t>(sites_.size()) - 1, x);
  }
}

bool CrystalGrowthEjection::BestCandidate(const Packing& packing, Point2 a_local, double angle,
                                          Point2* out, bool* on_lattice) {
  const std::vector<Point2>& corners = void_.corners;
  candidates_.clear();
  candidate_lattice_.clear();
  // The lattice neighbours of a: a disk there may freeze with it.
  for (int k = 0; k < 6; ++k) {
    candidates_.push_back(a_local + Step(angle, k));
    candidate_lattice_.push_back(1);
  }
  // The old positions of the disks in T (an enlisted neighbour may stay).
  for (const LocalDisk& s : void_.removed) {
    candidates_.push_back(s.center);
    candidate_lattice_.push_back(0);
  }
  // Centres with two corners on their circle: the farthest reach of a disk covering both.
  const double rho = r_ * kCoverShrink;
  for (size_t i = 0; i < corners.size(); ++i) {
    for (size_t j = i + 1; j < corners.size(); ++j) {
      Point2 xs[2];
      const int n = EqualCircleCrossings(corners[i], corners[j] - corners[i], rho, xs);
      for (int k = 0; k < n; ++k) {
        candidates_.push_back(xs[k]);
        candidate_lattice_.push_back(0);
      }
    }
  }
  // Around each corner, so that a lone corner has candidates too.
  for (const Point2& c : corners) {
    for (int k = 0; k < 6; ++k) {
      const double t = k * (std::numbers::pi / 3);
      candidates_.push_back(c + Vector2{rho * std::cos(t), rho * std::sin(t)});
      candidate_lattice_.push_back(0);
    }
  }
  const Circle mec = MinimumEnclosingCircle(corners);
  if (mec.radius < rho) {
    candidates_.push_back(mec.center);
    candidate_lattice_.push_back(0);
  }
  // Each candidate's clearance (its distance to the nearest other centre, capped at 2 r), or -1
  // when it is not an acceptable centre, and the corners it covers.
  const Domain& domain = packing.domain();
  const double clear = r_ * kClearShrink;
  const double reach = 2 * r_;
  const size_t m = std::min<size_t>(corners.size(), 64);
  clearance_.assign(candidates_.size(), -1);
  cover_.assign(candidates_.size(), 0);
  std::vector<int> options(m, 0);
  for (size_t k = 0; k < candidates_.size(); ++k) {
    const Point2 x = candidates_[k];
    const LocalDisk disk{-1, x, r_};
    uint64_t mask = 0;
    for (size_t c = 0; c < m; ++c) {
      if (StrictlyInside(corners[c], disk)) mask |= uint64_t{1} << c;
    }
    if (mask == 0) continue;
    const Point2 stored = domain.Wrap(x);
    if (!domain.periodic() && !domain.Contains(stored)) continue;
    double clearance = std::min(reach, Distance(x, a_local));
    bool ok = clearance >= clear;
    for (const Point2& y : placed_) {
      const double d = Distance(x, y);
      ok = ok && d >= clear;
      clearance = std::min(clearance, d);
    }
    if (!ok) continue;
    packing.ForEachWithin(stored, reach, [&](int32_t j, Vector2 d) {
      if (!ok || std::find(set_.begin(), set_.end(), j) != set_.end()) return;
      const double dist = Length(d);
      ok = dist >= clear;
      clearance = std::min(clearance, dist);
    });
    if (!ok) continue;
    clearance_[k] = clearance;
    cover_[k] = mask;
    for (size_t c = 0; c < m; ++c) options[c] += (mask >> c) & 1;
  }
  // The most constrained corner first (a corner nothing covers dooms the cover), then the
  // candidate covering it that covers the most corners (a lattice position wins ties), then the
  // one with the most clearance.
  int hardest = -1;
  for (size_t c = 0; c < m; ++c) {
    if (options[c] == 0) return false;
    if (hardest < 0 || options[c] < options[hardest]) hardest = static_cast<int>(c);
  }
  if (hardest < 0) return false;
  int best = -1;
  int best_score = -1;
  for (size_t k = 0; k < candidates_.size(); ++k) {
    if (((cover_[k] >> hardest) & 1) == 0) continue;
    const int score = 2 * std::popcount(cover_[k]) + candidate_lattice_[k];
    if (score > best_score || (score == best_score && clearance_[k] > clearance_[best])) {
      best_score = score;
      best = static_cast<int>(k);
    }
  }
  if (best < 0) return false;
  *out = candidates_[best];
  *on_lattice = candidate_lattice_[best] != 0;
  return true;
}

bool CrystalGrowthEjection::CoverVoid(const Packing& packing, Point2 a_local, double angle) {
  placed_.clear();
  placed_lattice_.clear();
  const int budget = std::min(options_.max_new_disks, static_cast<int>(set_.size()) - 1);
  while (!void_.corners.empty()) {
    if (static_cast<int>(placed_.size()) >= budget) return false;
    Point2 x;
    bool on_lattice = false;
    if (!BestCandidate(packing, a_local, angle, &x, &on_lattice)) return false;
    placed_.push_back(x);
    placed_lattice_.push_back(on_lattice ? 1 : 0);
    finder_.AddRemaining(&void_, {-1, x, r_});
    DropNearlyCovered(&void_);
  }
  return true;
}

bool CrystalGrowthEjection::Attach(Packing& packing, Point2 a, double angle,
                                   PhaseAttempt* outcome) {
  const Domain& domain = packing.domain();
  if (!domain.periodic() && !domain.Contains(a)) return false;
  // T: the mobile disks that would hold a strictly inside, and the nearest that covers it (first:
  // the void's frame).
  set_.clear();
  int32_t nearest = -1;
  double best = std::numeric_limits<double>::infinity();
  bool blocked = false;
  const double strict = r_ * kClearShrink;
  packing.ForEachWithin(a, r_ * (1 + kEps), [&](int32_t j, Vector2 d) {
    const double d2 = SquaredLength(d);
    if (IsFrozen(packing, j) || packing.pinned(j)) {  // neither is removed
      blocked = blocked || d2 < strict * strict;
      return;
    }
    if (d2 < strict * strict) set_.push_back(j);
    if (d2 < best) best = d2, nearest = j;
  });
  if (blocked || nearest < 0) return false;
  const auto it = std::find(set_.begin(), set_.end(), nearest);
  if (it == set_.end()) {
    set_.insert(set_.begin(), nearest);
  } else {
    std::iter_swap(set_.begin(), it);
  }
  for (int enlisted = 0;; ++enlisted) {
    finder_.Find(packing, set_, &void_);
    const Point2 a_local = finder_.ToLocal(void_.reference, a);
    finder_.AddRemaining(&void_, {-1, a_local, r_});
    DropNearlyCovered(&void_);
    const bool ok_cover = CoverVoid(packing, a_local, angle);
    if (ok_cover) break;
    if (enlisted >= options_.max_enlisted || void_.corners.empty()) return false;
    // Enlist the mobile neighbour nearest a corner still open.
    const Point2 first = packing.center(set_[0]);
    const double frame = domain.periodic() ? std::min(6 * r_, domain.side() / 2 - 3 * r_) : 6 * r_;
    int32_t pick = -1;
    double pick_d2 = 4 * r_ * r_;
    for (const Point2& c : void_.corners) {
      packing.ForEachWithin(domain.Wrap(c), 2 * r_, [&](int32_t j, Vector2 d) {
        const double d2 = SquaredLength(d);
        if (d2 >= pick_d2 || IsFrozen(packing, j) || packing.pinned(j) ||
            std::find(set_.begin(), set_.end(), j) != set_.end()) {
          return;
        }
        // T stays within the void's local frame around its first disk.
        if (domain.SquaredDistance(first, packing.center(j)) > frame * frame) return;
        pick_d2 = d2;
        pick = j;
      });
    }
    if (pick < 0) return false;
    set_.push_back(pick);
  }

  // Apply: T out (highest index first, so the disk swapped into a freed index is never in T),
  // then a and the covering disks in.
  std::vector<Point2> stored;
  stored.reserve(placed_.size());
  for (const Point2& x : placed_) stored.push_back(domain.Wrap(x));
  const auto removed = static_cast<int32_t>(set_.size());
  std::sort(set_.begin(), set_.end(), std::greater<>());
  for (const int32_t i : set_) RemoveDisk(packing, i);
  std::vector<int32_t> fresh;
  const auto add = [&](Point2 x) {
    const int32_t id = packing.Add(x);
    frozen_.push_back(0);
    frozen_at_.push_back(Point2{});
    angle_.push_back(0);
    return id;
  };
  fresh.push_back(add(a));
  Freeze(packing, fresh.back(), angle);
  for (size_t k = 0; k < stored.size(); ++k) {
    const int32_t id = add(stored[k]);
    // A lattice neighbour of a joins the crystal unless another crystal is too close.
    if (placed_lattice_[k] != 0 && SiteFree(packing, packing.center(id))) {
      Freeze(packing, id, angle);
      fresh.push_back(id);
    }
  }
  // Sites now within the lattice side of a new frozen disk are taken or blocked.
  std::vector<int32_t> stale;
  for (const int32_t f : fresh) {
    const Point2 c = packing.center(f);
    const double reach = lattice_ * (1 - kLatticeSlack);
    stale.clear();
    site_grid_.ForEachCandidate(c, reach, [&](int32_t m) {
      if (domain.SquaredDistance(c, sites_[m].position) < reach * reach) stale.push_back(m);
    });
    std::sort(stale.begin(), stale.end(), std::greater<>());
    for (const int32_t m : stale) EraseSite(m);
  }
  for (const int32_t f : fresh) AddSitesAround(packing, f);
  const auto added = static_cast<int32_t>(1 + stored.size());
  outcome->applied = true;
  outcome->moved = added;
  outcome->ejected = removed - added;
  outcome->injected = 0;
  return true;
}

Point2 CrystalGrowthEjection::NearestLatticeSite(const Packing& packing, Point2 x) const {
  const Vector2 a1 = Step(lattice_angle_, 0);
  const Vector2 a2 = Step(lattice_angle_, 1);
  const Vector2 d = packing.domain().Displacement(lattice_origin_, x);
  // d = u a1 + v a2; the nearest site is among the four around (u, v).
  const double det = a1.x * a2.y - a1.y * a2.x;
  const double u = (d.x * a2.y - d.y * a2.x) / det;
  const double v = (a1.x * d.y - a1.y * d.x) / det;
  Vector2 best{};
  double best_d2 = std::numeric_limits<double>::infinity();
  for (const double i : {std::floor(u), std::floor(u) + 1}) {
    for (const double j : {std::floor(v), std::floor(v) + 1}) {
      const Vector2 site = i * a1 + j * a2;
      const double d2 = SquaredLength(site - d);
      if (d2 < best_d2) best_d2 = d2, best = site;
    }
  }
  return packing.domain().Wrap(lattice_origin_ + best);
}

PhaseAttempt CrystalGrowthEjection::Seed(Packing& packing, TuningRng& rng) {
  // A mobile disk well away from every crystal starts a crystal: the first one freezes in place
  // with a random orientation; later ones (one_lattice) attach at the first lattice's site
  // nearest them, so that all grains are one lattice.
  for (int tries = 0; tries < 32; ++tries) {
    const auto s = static_cast<int32_t>(UniformIndex(rng, static_cast<uint64_t>(packing.size())));
    if (IsFrozen(packing, s) || packing.pinned(s)) continue;
    bool far = true;
    packing.ForEachWithin(packing.center(s), 2 * lattice_,
                          [&](int32_t j, Vector2) { far = far && !IsFrozen(packing, j); });
    if (!far) continue;
    if (options_.one_lattice && has_lattice_) {
      const Point2 site = NearestLatticeSite(packing, packing.center(s));
      if (!SiteFree(packing, site)) continue;
      PhaseAttempt outcome;
      if (!Attach(packing, site, lattice_angle_, &outcome)) continue;
      grown_since_retry_ = 0;
      return outcome;
    }
    const double angle = UniformReal(rng, 0, std::numbers::pi / 3);
    if (!has_lattice_) {
      has_lattice_ = true;
      lattice_origin_ = packing.center(s);
      lattice_angle_ = angle;
    }
    Freeze(packing, s, angle);
    AddSitesAround(packing, s);
    grown_since_retry_ = 0;
    return {};
  }
  return {};
}

PhaseAttempt CrystalGrowthEjection::ThinMobile(Packing& packing, TuningRng& rng) {
  const auto p = static_cast<int32_t>(UniformIndex(rng, static_cast<uint64_t>(packing.size())));
  if (IsFrozen(packing, p) || packing.pinned(p)) return {};
  const int64_t before = packing.size();
  const AttractorConstraints constraints{frozen_, lattice_};
  const PhaseAttempt outcome = attractor_.AttemptAt(packing, p, rng, &constraints);
  if (packing.size() < before) {
    // AttemptAt ejected p by swap-remove: mirror it.
    frozen_count_ -= frozen_[p];
    frozen_[p] = frozen_.back();
    frozen_at_[p] = frozen_at_.back();
    angle_[p] = angle_.back();
    frozen_.pop_back();
    frozen_at_.pop_back();
    angle_.pop_back();
  }
  return outcome;
}

PhaseAttempt CrystalGrowthEjection::Grow(Packing& packing, TuningRng& rng) {
  if (sites_.empty()) {
    if (grown_since_retry_ == 0) return Seed(packing, rng);
    // The front is used up: the rested sites get another round.
    grown_since_retry_ = 0;
    std::vector<Site> rested;
    rested.swap(resting_);
    const Domain& domain = packing.domain();
    const double merge = r_ * kLatticeSlack;
    for (Site& s : rested) {
      if (!SiteFree(packing, s.position)) continue;
      bool known = false;
      site_grid_.ForEachCandidate(s.position, merge, [&](int32_t m) {
        if (!known) {
          known = domain.SquaredDistance(s.position, sites_[m].position) <= merge * merge;
        }
      });
      if (known) continue;
      s.failures = 0;
      sites_.push_back(s);
      site_grid_.Insert(static_cast<int32_t>(sites_.size()) - 1, s.position);
    }
    if (sites_.empty()) return Seed(packing, rng);
  }
  // The most surrounded of a few random sites: filling concave spots keeps the front compact.
  auto k = static_cast<int32_t>(UniformIndex(rng, sites_.size()));
  int most = FrozenNeighbours(packing, sites_[k].position);
  for (int draw = 1; draw < options_.site_draws; ++draw) {
    const auto m = static_cast<int32_t>(UniformIndex(rng, sites_.size()));
    const int n = FrozenNeighbours(packing, sites_[m].position);
    if (n > most) most = n, k = m;
  }
  if (!SiteFree(packing, sites_[k].position)) {
    EraseSite(k);
    return {};
  }
  PhaseAttempt outcome;
  const Site site = sites_[k];
  if (Attach(packing, site.position, site.angle, &outcome)) {
    ++grown_since_retry_;
    return outcome;
  }
  if (++sites_[k].failures >= options_.max_site_failures) {
    resting_.push_back(sites_[k]);
    EraseSite(k);
  }
  return {};
}

PhaseAttempt CrystalGrowthEjection::Attempt(Packing& packing, TuningRng& rng) {
  if (packing.size() < 3) return {};
  Sync(packing);
  if (frozen_count_ == 0) return Seed(packing, rng);
  if (options_.attractor_share > 0 && UniformUnit(rng) < options_.attractor_share) {
    return ThinMobile(packing, rng);
  }
  return Grow(packing, rng);
}

}  // namespace disktune

#include "server/engine/phases/eject_neighbor_attractor.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "absl/strings/str_cat.h"
#include "server/engine/base/status_macros.h"
#include "server/engine/phases/eject_void_diameter.h"

namespace disktune {
namespace {

// Margins on the parameter line: a covering interval is taken a little inside r and a forbidden
// one a little outside, so that the point chosen passes the eps predicates after round-off.
constexpr double kCoverShrink = 1 - 4 * kEps;
constexpr double kExcludeGrow = 1 + 2 * kEps;

bool InCircle(const Circle& c, Point2 x) {
  const double reach = c.radius * (1 + kRoundOff) + kTinyLength;
  return SquaredDistance(c.center, x) <= reach * reach;
}

Circle CircleOf2(Point2 a, Point2 b) {
  const Point2 m{(a.x + b.x) / 2, (a.y + b.y) / 2};
  return {m, Distance(a, m)};
}

Circle CircleOf3(Point2 a, Point2 b, Point2 c) {
  const Vector2 ab = b - a, ac = c - a;
  const double d = 2 * Cross(ab, ac);
  if (std::abs(d) <= kCollinearSlack * (SquaredLength(ab) + SquaredLength(ac))) {
    // Collinear: the circle on the farthest pair.
    Circle best = CircleOf2(a, b);
    for (const Circle& c2 : {CircleOf2(a, c), CircleOf2(b, c)}) {
      if (c2.radius > best.radius) best = c2;
    }
    return best;
  }
  const double b2 = SquaredLength(ab), c2 = SquaredLength(ac);
  const Vector2 o{(ac.y * b2 - ab.y * c2) / d, (ab.x * c2 - ac.x * b2) / d};
  return {a + o, Length(o)};
}

// The open interval of t with |p + t u - c| < radius; false when empty.
bool InsideInterval(Point2 p, Vector2 u, double u2, Point2 c, double radius, double* lo,
                    double* hi) {
  const Vector2 w = p - c;
  const double b = Dot(w, u);
  const double disc = b * b - u2 * (SquaredLength(w) - radius * radius);
  if (disc <= 0) return false;
  const double s = std::sqrt(disc);
  *lo = (-b - s) / u2;
  *hi = (-b + s) / u2;
  return true;
}

bool Frozen(const AttractorConstraints* constraints, int32_t i) {
  return constraints != nullptr && static_cast<size_t>(i) < constraints->frozen.size() &&
         constraints->frozen[i] != 0;
}

// The first disk j other than the ignored ones that holds the stored point x strictly inside
// (|x - p_j| < r_j (1 - eps)), or -1 when x is accepted as a centre.
int32_t Blocker(const Packing& packing, Point2 x, int32_t ignore1, int32_t ignore2) {
  int32_t blocker = -1;
  packing.ForEachWithin(x, packing.max_radius(), [&](int32_t j, Vector2 d) {
    if (blocker >= 0 || j == ignore1 || j == ignore2) return;
    const double rj = packing.radius(j) * (1 - kEps);
    if (SquaredLength(d) < rj * rj) blocker = j;
  });
  return blocker;
}

// The density one disk of radius r adds: pi (r / 2)^2 / area.
double DiskDensity(const Packing& packing, double r) {
  return std::numbers::pi * r * r / 4 / packing.domain().area();
}

}  // namespace

Circle MinimumEnclosingCircle(std::span<const Point2> points) {
  if (points.empty()) return {};
  Circle c{points[0], 0};
  for (size_t i = 1; i < points.size(); ++i) {
    if (InCircle(c, points[i])) continue;
    c = {points[i], 0};
    for (size_t j = 0; j < i; ++j) {
      if (InCircle(c, points[j])) continue;
      c = CircleOf2(points[i], points[j]);
      for (size_t k = 0; k < j; ++k) {
        if (!InCircle(c, points[k])) c = CircleOf3(points[i], points[j], points[k]);
      }
    }
  }
  return c;
}

absl::StatusOr<NeighborAttractorEjection> NeighborAttractorEjection::Create(
    const Packing& packing, const NeighborAttractorEjectionOptions& options) {
  if (options.max_samples < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_samples must be >= 0, got ", options.max_samples));
  }
  ASSIGN_OR_RETURN(VoidCornerFinder finder,
                   VoidCornerFinder::Create(packing.domain(), packing.max_radius()));
  return NeighborAttractorEjection(std::move(finder), options);
}

PhaseAttempt NeighborAttractorEjection::Attempt(Packing& packing, TuningRng& rng) {
  if (packing.size() < 2) return {};
  const auto p = static_cast<int32_t>(UniformIndex(rng, static_cast<uint64_t>(packing.size())));
  return AttemptAt(packing, p, rng);
}

bool NeighborAttractorEjection::AttractedPosition(const Packing& packing, int32_t p, int32_t q,
                                                  const AttractorConstraints* constraints,
                                                  Point2* out) {
  const int32_t single[1] = {q};
  finder_.Find(packing, single, &void_);
  // A crossing-free circle or a void without corners gives no covering interval to follow.
  if (void_.corners.empty() || void_.circle_points) return false;
  const Domain& domain = packing.domain();
  const bool uniform = packing.sizing().uniform();
  const Point2 q_local = void_.removed[0].center;
  const Point2 p_local = finder_.ToLocal(void_.reference, packing.center(p));
  const Vector2 u = q_local - p_local;  // x(t) = p + t u: t = 0 at p, t = 1 at q
  const double u2 = SquaredLength(u);
  if (u2 == 0) return false;
  const double rq = packing.radius(q);

  // Where a disk of radius `radius` on the segment covers every corner of q's void: [lo, hi].
  const auto covering = [&](double radius, double* lo, double* hi) {
    *lo = 0, *hi = 1;
    for (const Point2& c : void_.corners) {
      double a, b;
      if (!InsideInterval(p_local, u, u2, c, radius * kCoverShrink, &a, &b)) return false;
      *lo = std::max(*lo, a);
      *hi = std::min(*hi, b);
      if (*lo > *hi) return false;
    }
    return true;
  };
  double lo, hi;
  if (!covering(rq, &lo, &hi)) return false;
  // Minus where the centre would lie inside another disk (p's excepted).
  excluded_.clear();
  const double length = std::sqrt(u2);
  const double frozen_exclusion = constraints != nullptr ? constraints->frozen_exclusion : 0;
  const double reach = length + std::max(packing.max_radius(), frozen_exclusion);
  packing.ForEachWithin(packing.center(q), reach, [&](int32_t j, Vector2 d) {
    if (j == p || j == q) return;
    double rj = packing.radius(j);
    if (Frozen(constraints, j)) rj = std::max(rj, frozen_exclusion);
    double a, b;
    // Variable radii search the whole segment below (the radius at q' changes its interval).
    if (InsideInterval(p_local, u, u2, q_local + d, rj * kExcludeGrow, &a, &b) &&
        b > (uniform ? lo : 0) && a < (uniform ? hi : 1)) {
      excluded_.emplace_back(a, b);
    }
  });
  // The first parameter >= t outside every forbidden interval.
  const auto allowed_from = [&](double t) {
    for (bool changed = true; changed;) {
      changed = false;
      for (const auto& [a, b] : excluded_) {
        if (a < t && t < b) {
          t = b;
          changed = true;
        }
      }
    }
    return t;
  };
  // The exact predicates at x(t), with the radius there.
  const auto accepted_at = [&](double t, Point2* stored_out) {
    const Point2 x = p_local + t * u;
    const Point2 stored = domain.Wrap(x);
    if (!domain.periodic() && !domain.Contains(stored)) return false;
    const LocalDisk candidate{-1, x, uniform ? rq : packing.sizing().Radius(stored)};
    for (const Point2& c : void_.corners) {
      if (!StrictlyInside(c, candidate)) return false;
    }
    if (Blocker(packing, stored, p, q) >= 0) return false;
    if (!uniform && !finder_.CoversVoid(void_, std::span<const LocalDisk>(&candidate, 1), false)) {
      return false;
    }
    *stored_out = stored;
    return true;
  };
  double t = allowed_from(lo);
  // No room, or no closer to p than q already is.
  if (t > hi || t >= 1 - kRoundOff) return false;
  if (accepted_at(t, out)) return true;
  if (uniform) return false;
  // Variable radii: q' was found with q's present radius, but the radius at q' differs (paper
  // section 5). First follow the radius: the covering interval for the radius at the point found
  // gives the next point, a few times (towards p where r grows, towards q where it shrinks).
  double tried = t;
  for (int round = 0; round < 3; ++round) {
    const double r_here = packing.sizing().Radius(domain.Wrap(p_local + tried * u));
    double lo_here, hi_here;
    if (!covering(r_here, &lo_here, &hi_here)) break;
    const double next = allowed_from(lo_here);
    if (next > hi_here || next >= 1 - kRoundOff || std::abs(next - tried) <= 1e-9) break;
    if (accepted_at(next, out)) return true;
    tried = next;
  }
  // Then the paper's search along q'q (q'' = q + 0.9 (q' - q), there up to three times, which
  // stops at most 0.73 of the way from q'), as a bisection between the closest point that failed
  // and q itself, which covers its own void: six halvings come within 1/64 of segment q'q of the
  // closest accepted point.
  double bad = t, good = 1;
  Point2 best;
  bool found = false;
  for (int k = 0; k < 6; ++k) {
    const double mid = allowed_from((bad + good) / 2);
    if (mid >= good) {
      good = (bad + good) / 2;  // inside a disk up to `good`: nothing to find in between
      continue;
    }
    Point2 stored;
    if (accepted_at(mid, &stored)) {
      good = mid, best = stored, found = true;
    } else {
      bad = mid;
    }
  }
  if (!found) return false;
  *out = best;
  return true;
}

bool NeighborAttractorEjection::RelocateTarget(const Packing& packing, int32_t p, TuningRng& rng,
                                               Point2* out) {
  // void_ holds p's remaining void.
  if (void_.corners.empty() || void_.circle_points) return false;
  const Domain& domain = packing.domain();
  const bool uniform = packing.sizing().uniform();
  const double rp = uniform ? packing.radius(p) : packing.max_radius();
  const Circle mec = MinimumEnclosingCircle(void_.corners);
  if (mec.radius >= rp * kCoverShrink) return false;
  // Accepts a local point x as p's new centre; otherwise reports the disk that holds it, if any.
  const auto accept = [&](Point2 x, int32_t* blocker) {
    *blocker = -1;
    const Point2 stored = domain.Wrap(x);
    if (!domain.periodic() && !domain.Contains(stored)) return false;
    const LocalDisk candidate{-1, x, uniform ? rp : packing.sizing().Radius(stored)};
    for (const Point2& c : void_.corners) {
      if (!StrictlyInside(c, candidate)) return false;
    }
    *blocker = Blocker(packing, stored, p, -1);
    if (*blocker >= 0) return false;
    if (!uniform && !finder_.CoversVoid(void_, std::span<const LocalDisk>(&candidate, 1), false)) {
      return false;
    }
    *out = stored;
    return true;
  };
  int32_t blocker;
  if (accept(mec.center, &blocker)) return true;
  // The void is not convex: push the centre radially out of the disk that holds it.
  for (int round = 0; round < 3 && blocker >= 0; ++round) {
    const Point2 c = finder_.ToLocal(void_.reference, packing.center(blocker));
    const Vector2 d = mec.center - c;
    const double len = Length(d);
    if (len == 0) break;
    const Point2 x = c + (packing.radius(blocker) * kExcludeGrow / len) * d;
    if (accept(x, &blocker)) return true;
  }
  // Else sample the region whose points cover every corner (as the sifted disks do).
  Box2 box;
  if (options_.max_samples == 0 || !DiskIntersectionBox(void_.corners, rp * kCoverShrink, &box)) {
    return false;
  }
  for (int k = 0; k < options_.max_samples; ++k) {
    const Point2 x{UniformReal(rng, box.lo.x, box.hi.x), UniformReal(rng, box.lo.y, box.hi.y)};
    if (accept(x, &blocker)) return true;
  }
  return false;
}

PhaseAttempt NeighborAttractorEjection::AttemptAt(Packing& packing, int32_t p, TuningRng& rng,
                                                  const AttractorConstraints* constraints) {
  if (p < 0 || p >= packing.size() || Frozen(constraints, p) || packing.pinned(p)) return {};
  const int32_t single[1] = {p};
  finder_.Find(packing, single, &void_);
  if (void_.corners.empty() && !void_.circle_points) {
    // p is covered by the others already.
    packing.Remove(p);
    PhaseAttempt outcome;
    outcome.applied = true;
    outcome.ejected = 1;
    return outcome;
  }
  const double rp = packing.radius(p);
  neighbours_.clear();
  packing.ForEachWithin(packing.center(p), rp + packing.max_radius(), [&](int32_t j, Vector2 d) {
    const double reach = rp + packing.radius(j);
    // Pinned disks are not attracted; they stay as obstacles.
    if (j != p && SquaredLength(d) < reach * reach && !Frozen(constraints, j) &&
        !packing.pinned(j)) {
      neighbours_.push_back(j);
    }
  });
  // Random order (the grid's order is fixed for a state, so this stays deterministic).
  for (size_t i = neighbours_.size(); i > 1; --i) {
    std::swap(neighbours_[i - 1], neighbours_[UniformIndex(rng, i)]);
  }
  const Point2 p_old = packing.center(p);
  const double density_before = packing.density();
  const bool uniform = packing.sizing().uniform();
  undo_.clear();
  // AttractedPosition computes q's void in void_; after a move void_ is p's remaining void again.
  bool p_void = true;
  for (const int32_t q : neighbours_) {
    Point2 target;
    p_void = false;
    if (!AttractedPosition(packing, p, q, constraints, &target)) continue;
    undo_.emplace_back(q, packing.center(q));
    packing.Move(q, target);
    finder_.Find(packing, single, &void_);
    p_void = true;
    if (void_.corners.empty() && !void_.circle_points) {
      // Variable radii: the attracted disks may have grown by more than p's removal takes.
      if (!uniform && packing.density() - DiskDensity(packing, rp) > density_before) break;
      packing.Remove(p);
      PhaseAttempt outcome;
      outcome.applied = true;
      outcome.ejected = 1;
      outcome.moved = static_cast<int32_t>(undo_.size());
      return outcome;
    }
  }
  if (undo_.empty()) return {};
  // When the last neighbours could not move, void_ holds the last one's void: p's again.
  if (!p_void) finder_.Find(packing, single, &void_);
  // void_ is p's remaining void (or empty after the break above, which no relocation suits): at
  // least some geometric progress by moving p into it.
  Point2 target;
  if (RelocateTarget(packing, p, rng, &target)) {
    packing.Move(p, target);
    if (uniform || packing.density() <= density_before) {
      PhaseAttempt outcome;
      outcome.applied = true;
      outcome.moved = static_cast<int32_t>(undo_.size()) + 1;
      return outcome;
    }
    packing.Move(p, p_old);
  }
  // No position covers p's remaining void (or it would raise the density): put everything back.
  // Keeping the neighbours' moves with p in place is valid too, but measured worse: the torus at
  // r = 0.01 then saturates at 0.354 instead of 0.350.
  for (auto it = undo_.rbegin(); it != undo_.rend(); ++it) packing.Move(it->first, it->second);
  undo_.clear();
  return {};
}

}  // namespace disktune

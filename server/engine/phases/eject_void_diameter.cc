#include "server/engine/phases/eject_void_diameter.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "server/engine/base/status_macros.h"
#include "server/engine/geometry/circle_crossing.h"

namespace disktune {

bool DiskIntersectionBox(const std::vector<Point2>& centers, double radius, Box2* box) {
  if (centers.empty()) return false;
  // Crossings sit on two circles exactly; round-off must not drop them.
  const double reach = radius * (1 + kRoundOff);
  const double reach2 = reach * reach;
  bool any = false;
  const auto keep = [&](Point2 q) {
    for (const Point2& c : centers) {
      if (SquaredDistance(q, c) > reach2) return;
    }
    if (!any) {
      box->lo = box->hi = q;
      any = true;
      return;
    }
    box->lo.x = std::min(box->lo.x, q.x);
    box->lo.y = std::min(box->lo.y, q.y);
    box->hi.x = std::max(box->hi.x, q.x);
    box->hi.y = std::max(box->hi.y, q.y);
  };
  for (const Point2& c : centers) {
    keep({c.x + radius, c.y});
    keep({c.x - radius, c.y});
    keep({c.x, c.y + radius});
    keep({c.x, c.y - radius});
  }
  for (size_t i = 0; i < centers.size(); ++i) {
    for (size_t j = i + 1; j < centers.size(); ++j) {
      Point2 xs[2];
      if (EqualCircleCrossings(centers[i], centers[j] - centers[i], radius, xs) == 0) {
        if (centers[i] == centers[j]) continue;
        return false;  // two disks apart: empty intersection
      }
      keep(xs[0]);
      keep(xs[1]);
    }
  }
  return any;
}

absl::StatusOr<VoidDiameterEjection> VoidDiameterEjection::Create(
    const Packing& packing, const VoidDiameterEjectionOptions& options) {
  if (options.max_samples < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_samples must be >= 1, got ", options.max_samples));
  }
  ASSIGN_OR_RETURN(VoidCornerFinder finder,
                   VoidCornerFinder::Create(packing.domain(), packing.max_radius()));
  return VoidDiameterEjection(std::move(finder), options);
}

PhaseAttempt VoidDiameterEjection::Attempt(Packing& packing, TuningRng& rng) {
  if (packing.size() < 2) return {};
  const auto a = static_cast<int32_t>(UniformIndex(rng, static_cast<uint64_t>(packing.size())));
  return AttemptAt(packing, a, rng);
}

PhaseAttempt VoidDiameterEjection::AttemptAt(Packing& packing, int32_t a, TuningRng& rng) {
  if (packing.size() < 2 || a < 0 || a >= packing.size()) return {};
  const double ra = packing.radius(a);
  neighbours_.clear();
  packing.ForEachWithin(packing.center(a), ra + packing.max_radius(), [&](int32_t j, Vector2 d) {
    const double reach = ra + packing.radius(j);
    if (j != a && SquaredLength(d) < reach * reach) neighbours_.push_back(j);
  });
  if (neighbours_.empty()) return {};
  // The grid's visiting order is fixed for a given packing state, so the pick is deterministic.
  const int32_t b = neighbours_[UniformIndex(rng, neighbours_.size())];
  return AttemptOn(packing, a, b, rng);
}

PhaseAttempt VoidDiameterEjection::AttemptOn(Packing& packing, int32_t a, int32_t b,
                                             TuningRng& rng) {
  if (a == b || a < 0 || b < 0 || a >= packing.size() || b >= packing.size()) return {};
  if (packing.pinned(a) || packing.pinned(b)) return {};  // pinned disks stay
  const int32_t removed[2] = {a, b};
  finder_.Find(packing, removed, &void_);
  // No corner: a and b are covered by the others without the new disk; that is an ejection of two,
  // which this phase does not do.
  if (void_.corners.empty()) return {};
  const Domain& domain = packing.domain();
  const SizingFunction& sizing = packing.sizing();
  const bool uniform = sizing.uniform();
  // The new centre x must hold every corner strictly inside its disk: |x - c| < r(x) (1 - eps).
  const double r_bound = (uniform ? packing.radius(a) : packing.max_radius()) * (1 - kEps);
  Box2 box;
  if (!DiskIntersectionBox(void_.corners, r_bound, &box)) return {};
  const double r_max = packing.max_radius();
  for (int sample = 0; sample < options_.max_samples; ++sample) {
    const Point2 x{UniformReal(rng, box.lo.x, box.hi.x), UniformReal(rng, box.lo.y, box.hi.y)};
    const Point2 stored = domain.Wrap(x);
    const double rx = uniform ? packing.radius(a) : sizing.Radius(stored);
    const LocalDisk candidate{-1, x, rx};
    bool ok = true;
    for (const Point2& c : void_.corners) {
      if (!StrictlyInside(c, candidate)) {
        ok = false;
        break;
      }
    }
    if (!ok) continue;
    for (const LocalDisk& q : void_.remaining) {
      if (StrictlyInside(x, q)) {
        ok = false;
        break;
      }
    }
    if (!ok) continue;
    if (!domain.periodic() && !domain.Contains(stored)) continue;
    // Disks that do not meet a's or b's may still hold x: ask the grid.
    packing.ForEachWithin(stored, r_max, [&](int32_t j, Vector2 d) {
      if (!ok || j == a || j == b) return;
      const double rj = packing.radius(j) * (1 - kEps);
      if (SquaredLength(d) < rj * rj) ok = false;
    });
    if (!ok) continue;
    // Variable radii: the new disk must not outweigh the two it replaces (density must fall).
    if (!uniform &&
        rx * rx >= packing.radius(a) * packing.radius(a) + packing.radius(b) * packing.radius(b)) {
      continue;
    }
    if (!uniform && !finder_.CoversVoid(void_, std::span<const LocalDisk>(&candidate, 1), false)) {
      continue;
    }
    packing.Move(a, stored);
    packing.Remove(b);
    PhaseAttempt outcome;
    outcome.applied = true;
    outcome.ejected = 1;
    outcome.moved = 1;
    return outcome;
  }
  return {};
}

}  // namespace disktune

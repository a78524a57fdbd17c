#include "server/engine/nonobtuse/forced_subsegments.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <span>
#include <utility>
#include <vector>

#include "server/engine/geometry/circle_crossing.h"
#include "server/engine/geometry/tolerance.h"
#include "server/engine/nonobtuse/sharp_corners.h"
#include "server/engine/sampling/boundary_sampling.h"

namespace disktune {
namespace {

// The far side is cut into this many cells a side, and a cell the tests cannot settle is split
// in four, at most this many times.
constexpr int kBaseCells = 16;
constexpr int kSplits = 5;
// Witness candidates: at these fractions of h - r_max from M, at every kWitnessStepDeg from AB.
constexpr double kWitnessReaches[] = {0.9, 0.6, 0.3};
constexpr int kWitnessStepDeg = 10;

// A sub-segment's frame: its middle, unit direction and inward normal, half length, and the
// boundary edge it lies on.
struct Frame {
  Point2 m;
  Vector2 u, n;
  double h = 0;
  int32_t edge = -1;
};

class Certifier {
 public:
  Certifier(const Packing& packing, const Frame& frame, double r_lo, double r_hi)
      : packing_(packing), domain_(packing.domain()), f_(frame), r_lo_(r_lo), r_hi_(r_hi) {}

  // Whether no boundary edge but the sub-segment's own, and no other constraint of the mesh (a
  // sub-segment or a chord across a skipped vertex), enters the open half disk H: then H lies in
  // D and its points see each other.
  bool HalfDiskClear(std::span<const Segment2> constraints) const {
    std::vector<int32_t> edges;
    domain_.EdgesWithin(f_.m, f_.h, &edges);
    for (const int32_t k : edges) {
      if (k != f_.edge && Enters(domain_.boundary()[static_cast<size_t>(k)])) return false;
    }
    return std::none_of(constraints.begin(), constraints.end(),
                        [&](const Segment2& s) { return Enters(s); });
  }

  bool CoveredByPinned(Point2 p) const {
    bool covered = false;
    packing_.ForEachWithin(p, packing_.max_radius() * (1 + kEps), [&](int32_t j, Vector2 d) {
      const double rj = packing_.radius(j) * (1 + kEps);
      covered = covered || (packing_.pinned(j) && SquaredLength(d) <= rj * rj);
    });
    return covered;
  }

  // Whether no valid centre within r_hi of p lies across AB's line: every cell of the far side
  // is outside D or inside a pinned disk's conflict radius.
  bool FarSideEmpty(Point2 p) const {
    const double side = 2 * r_hi_ / kBaseCells;
    for (int i = 0; i < kBaseCells; ++i) {
      for (int j = 0; j < kBaseCells; ++j) {
        const Point2 x{p.x - r_hi_ + (i + 0.5) * side, p.y - r_hi_ + (j + 0.5) * side};
        if (!CellSafe(p, x, side / 2, kSplits)) return false;
      }
    }
    return true;
  }

 private:
  // Whether the square of half-side `half` around x holds no valid centre within r_hi of p on the
  // far side of AB's line.
  bool CellSafe(Point2 p, Point2 x, double half, int splits) const {
    const double hd = half * std::numbers::sqrt2;               // the cell's half diagonal
    if (Distance(x, p) > r_hi_ * (1 + kEps) + hd) return true;  // covers within r (1 + kEps)
    if (Dot(x - f_.m, f_.n) > hd) return true;                  // wholly on the near side: in H
    // Inside a pinned disk's conflict radius: a mobile disk in the cell has radius at least
    // r(x) - hd (the sizing is 1-Lipschitz), and r_lo.
    const double r_cell = std::max(r_lo_, packing_.sizing().Radius(x) - hd);
    bool conflict = false;
    packing_.ForEachWithin(x, packing_.max_radius() + hd, [&](int32_t j, Vector2 d) {
      if (conflict || !packing_.pinned(j)) return;
      const double reach = std::min(r_cell, packing_.radius(j)) * (1 - kEps) - hd;
      conflict = reach > 0 && SquaredLength(d) < reach * reach;
    });
    if (conflict) return true;
    std::vector<int32_t> edges;
    domain_.EdgesWithin(x, hd, &edges);
    if (edges.empty() && !domain_.Contains(x)) return true;  // wholly outside D
    if (edges.size() == 1 && edges[0] == f_.edge) {
      // Only AB's edge crosses the cell, end to end (neither end inside): its far part is outside
      // D, its near part in H.
      const Segment2& s = domain_.boundary()[static_cast<size_t>(f_.edge)];
      if (Distance(x, s.a) > hd && Distance(x, s.b) > hd) return true;
    }
    if (splits == 0) return false;
    const double q = half / 2;
    for (const double dx : {-q, q}) {
      for (const double dy : {-q, q}) {
        if (!CellSafe(p, {x.x + dx, x.y + dy}, q, splits - 1)) return false;
      }
    }
    return true;
  }

  // Whether segment s has a point inside the disk of radius h around M deeper than round-off on
  // the near side. The part of s inside the disk runs between its crossings with the circle and
  // its ends inside; the depth is linear along s, so its largest value there is at one of those.
  bool Enters(const Segment2& s) const {
    Point2 ends[4];
    int n = SegmentCrossings(s, f_.m, f_.h, ends);
    for (const Point2 e : {s.a, s.b}) {
      if (SquaredDistance(e, f_.m) < f_.h * f_.h) ends[n++] = e;
    }
    for (int k = 0; k < n; ++k) {
      if (Dot(ends[k] - f_.m, f_.n) > 1e-9 * f_.h) return true;
    }
    return false;
  }

  const Packing& packing_;
  const Domain& domain_;
  const Frame f_;
  const double r_lo_, r_hi_;
};

}  // namespace

std::vector<ForcedSubsegment> SubsegmentsForcingObtuse(const Packing& packing) {
  std::vector<ForcedSubsegment> forced;
  const Domain& domain = packing.domain();
  if (domain.periodic()) return forced;
  const SizingFunction& sizing = packing.sizing();
  const Box2& box = domain.bounding_box();
  const double tiny = kOnBoundarySlack * std::max(box.width(), box.height());
  std::vector<int32_t> edges;
  const std::vector<std::pair<int32_t, int32_t>> subsegments = BoundarySubsegmentDisks(packing);
  std::vector<Segment2> near;  // the other constraints near a candidate
  for (const auto& [a, b] : subsegments) {
    const Point2 pa = packing.center(a), pb = packing.center(b);
    Frame f;
    f.h = Distance(pa, pb) / 2;
    f.m = {(pa.x + pb.x) / 2, (pa.y + pb.y) / 2};
    // A cheap first test (r_hi below is at least r(M)): almost every sub-segment is under 2 r.
    if (!(f.h > sizing.Radius(f.m))) continue;
    // A covering disk has radius <= max_radius(), so lies within that of the witness.
    double r_lo = 0, r_hi = 0;
    SizingRangeNear(sizing, f.m, f.h + sizing.max_radius(), &r_lo, &r_hi);
    // The witnesses lie within 0.9 (h - r_hi) of M, so a centre that covers one is inside the
    // circle by 0.1 (h - r_hi) or more: its angle on AB above 90 degrees by far more than the
    // obtuse rule's 1e-9 when h - r_hi > 1e-5 h.
    if (!(f.h - r_hi > 1e-5 * f.h)) continue;
    // AB must lie on one boundary edge (not a chord), the domain on its side n.
    domain.EdgesWithin(f.m, tiny, &edges);
    if (edges.size() != 1) continue;
    f.edge = edges[0];
    const Segment2& e = domain.boundary()[static_cast<size_t>(f.edge)];
    if (SquaredDistanceToSegment(pa, e) > tiny * tiny ||
        SquaredDistanceToSegment(pb, e) > tiny * tiny) {
      continue;
    }
    f.u = (1 / (2 * f.h)) * (pb - pa);
    f.n = {-f.u.y, f.u.x};
    if (!domain.Contains(f.m + (1e-6 * f.h) * f.n)) f.n = -1.0 * f.n;
    if (!domain.Contains(f.m + (1e-6 * f.h) * f.n)) continue;
    near.clear();
    for (const auto& [c, d] : subsegments) {
      if ((c == a && d == b) || (c == b && d == a)) continue;
      const Segment2 s{packing.center(c), packing.center(d)};
      if (SquaredDistanceToSegment(f.m, s) < f.h * f.h) near.push_back(s);
    }
    const Certifier certifier(packing, f, r_lo, r_hi);
    if (!certifier.HalfDiskClear(near)) continue;
    bool found = false;
    for (const double fraction : kWitnessReaches) {
      const double rho = fraction * (f.h - r_hi);
      for (int deg = kWitnessStepDeg; deg < 180 && !found; deg += kWitnessStepDeg) {
        const double t = deg * std::numbers::pi / 180;
        const Point2 p = f.m + rho * (std::cos(t) * f.u + std::sin(t) * f.n);
        if (certifier.CoveredByPinned(p) || !certifier.FarSideEmpty(p)) continue;
        forced.push_back({a, b, 2 * f.h / r_hi, p});
        found = true;
      }
      if (found) break;
    }
  }
  return forced;
}

}  // namespace disktune

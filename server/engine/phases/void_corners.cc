#include "server/engine/phases/void_corners.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "server/engine/geometry/circle_crossing.h"

namespace disktune {

absl::StatusOr<VoidCornerFinder> VoidCornerFinder::Create(const Domain& domain, double max_radius) {
  if (!std::isfinite(max_radius) || max_radius <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_radius must be finite and > 0, got ", max_radius));
  }
  if (domain.periodic()) {
    if (domain.side() < 8 * max_radius) {
      return absl::FailedPreconditionError(absl::StrCat(
          "the torus side (", domain.side(), ") must be at least 8 times the largest radius (",
          max_radius, ") for voids to be local; use a smaller radius or a larger torus"));
    }
    return VoidCornerFinder(domain, max_radius);
  }
  return VoidCornerFinder(domain, max_radius);
}

VoidCornerFinder::VoidCornerFinder(Domain domain, double max_radius)
    : domain_(std::move(domain)), max_radius_(max_radius) {}

LocalVoid VoidCornerFinder::Find(const Packing& packing, std::span<const int32_t> removed) const {
  LocalVoid v;
  Find(packing, removed, &v);
  return v;
}

void VoidCornerFinder::Find(const Packing& packing, std::span<const int32_t> removed,
                            LocalVoid* out) const {
  out->removed.clear();
  out->remaining.clear();
  out->corners.clear();
  if (removed.empty()) return;
  const Point2 ref = packing.center(removed[0]);
  out->reference = ref;
  for (const int32_t s : removed) {
    out->removed.push_back({s, ToLocal(ref, packing.center(s)), packing.radius(s)});
  }
  const bool single = removed.size() == 1;
  for (const LocalDisk& s : out->removed) {
    packing.ForEachWithin(packing.center(s.index), s.radius + max_radius_,
                          [&](int32_t j, Vector2 d) {
                            if (std::find(removed.begin(), removed.end(), j) != removed.end()) {
                              return;
                            }
                            const double rj = packing.radius(j);
                            // Only a disk whose circle meets S's disk can hold a point of it.
                            const double reach = (s.radius + rj) * (1 + kEps);
                            if (SquaredLength(d) >= reach * reach) return;
                            if (!single) {
                              for (const LocalDisk& q : out->remaining) {
                                if (q.index == j) return;
                              }
                            }
                            const Point2 c = domain_.periodic() ? s.center + d : packing.center(j);
                            out->remaining.push_back({j, c, rj});
                          });
  }
  ComputeCorners(out);
}

void VoidCornerFinder::PrepareTests(const LocalVoid& v) const {
  const auto test_disk = [](const LocalDisk& d) {
    const double strict = d.radius * (1 - kEps), cover = d.radius * (1 + kEps);
    return TestDisk{d.center.x, d.center.y, strict * strict, cover * cover};
  };
  removed_tests_.resize(v.removed.size());
  for (size_t k = 0; k < v.removed.size(); ++k) removed_tests_[k] = test_disk(v.removed[k]);
  const size_t n = v.remaining.size();
  const size_t padded = (n + kLanes - 1) / kLanes * kLanes;
  // Padding: a disk of squared radius -1 contains no point.
  remaining_x_.assign(padded, 0.0);
  remaining_y_.assign(padded, 0.0);
  remaining_strict2_.assign(padded, -1.0);
  for (size_t k = 0; k < n; ++k) {
    const TestDisk t = test_disk(v.remaining[k]);
    remaining_x_[k] = t.x;
    remaining_y_[k] = t.y;
    remaining_strict2_[k] = t.strict2;
  }
}

bool VoidCornerFinder::StrictlyInsideRemaining(Point2 x) const {
  const double* px = remaining_x_.data();
  const double* py = remaining_y_.data();
  const double* ps = remaining_strict2_.data();
  const size_t n = remaining_x_.size();
  for (size_t k = 0; k < n; k += kLanes) {
    bool inside = false;
    for (size_t l = 0; l < kLanes; ++l) {
      const double dx = x.x - px[k + l], dy = x.y - py[k + l];
      inside |= dx * dx + dy * dy < ps[k + l];
    }
    if (inside) return true;
  }
  return false;
}

// x is a corner when it lies in the closure of S's union, strictly inside no remaining disk,
// (for a point on S's own circles s1, s2) strictly inside no other disk of S, and in D. The
// tests read the scratch PrepareTests filled for v.
void VoidCornerFinder::Consider(const LocalVoid& v, Point2 x, int s1, int s2, bool check_domain,
                                std::vector<Point2>* corners) const {
  bool in_union = false;
  for (const TestDisk& s : removed_tests_) {
    const double dx = x.x - s.x, dy = x.y - s.y;
    if (dx * dx + dy * dy <= s.cover2) {
      in_union = true;
      break;
    }
  }
  if (!in_union) return;
  if (s1 >= 0) {
    for (int k = 0; k < static_cast<int>(removed_tests_.size()); ++k) {
      const TestDisk& s = removed_tests_[k];
      const double dx = x.x - s.x, dy = x.y - s.y;
      if (k != s1 && k != s2 && dx * dx + dy * dy < s.strict2) return;
    }
  }
  if (StrictlyInsideRemaining(x)) return;
  if (check_domain && !domain_.periodic() && !domain_.Contains(x)) return;
  const double merge = v.removed[0].radius * kEps;
  for (const Point2& c : *corners) {
    if (SquaredDistance(c, x) <= merge * merge) return;
  }
  corners->push_back(x);
}

void VoidCornerFinder::GatherBoundary(const std::vector<LocalDisk>& removed) const {
  segment_scratch_.clear();
  vertex_scratch_.clear();
  if (domain_.periodic() || removed.empty()) return;
  Box2 box{removed[0].center, removed[0].center};
  for (const LocalDisk& s : removed) {
    const double r = s.radius * (1 + kEps);
    box.lo.x = std::min(box.lo.x, s.center.x - r);
    box.lo.y = std::min(box.lo.y, s.center.y - r);
    box.hi.x = std::max(box.hi.x, s.center.x + r);
    box.hi.y = std::max(box.hi.y, s.center.y + r);
  }
  domain_.EdgesNear(box, &segment_scratch_);
  const std::vector<Segment2>& edges = domain_.boundary();
  for (const int32_t id : segment_scratch_) {
    if (box.Contains(edges[id].a)) vertex_scratch_.push_back(edges[id].a);
  }
}

void VoidCornerFinder::ComputeCorners(LocalVoid* v) const {
  const std::vector<LocalDisk>& removed = v->removed;
  const std::vector<LocalDisk>& remaining = v->remaining;
  std::vector<Point2>* corners = &v->corners;
  corners->clear();
  v->circle_points = false;
  if (removed.empty()) return;
  PrepareTests(*v);

  Point2 xs[2];
  std::vector<int>& s_crossings = crossing_counts_;
  s_crossings.assign(removed.size(), 0);
  if (removed.size() == 1) {
    // The common case (every phase's single-disk void), written out: a candidate must lie in S's
    // one disk, and no other disk of S can hide it. Same corners as the general loops below.
    const LocalDisk& s = removed[0];
    const double cover2 = s.radius * (1 + kEps) * (s.radius * (1 + kEps));
    const double merge2 = s.radius * kEps * (s.radius * kEps);
    const bool check_domain = !domain_.periodic();
    const auto accept = [&](Point2 x) {
      if (StrictlyInsideRemaining(x)) return;
      if (check_domain && !domain_.Contains(x)) return;
      for (const Point2& c : *corners) {
        if (SquaredDistance(c, x) <= merge2) return;
      }
      corners->push_back(x);
    };
    // Whether two circles cross is a coin toss for the branch predictor: the pairs that do, and
    // then their crossings inside S, are gathered without branches first.
    const size_t n_remaining = remaining.size();
    pair_scratch_.resize(n_remaining);
    point_scratch_.resize(2 * n_remaining);
    for (size_t i = 0; i < n_remaining; ++i) {
      const double xi = remaining[i].center.x, yi = remaining[i].center.y;
      const double ri = remaining[i].radius;
      size_t crossing = 0;
      for (size_t j = i + 1; j < n_remaining; ++j) {
        const double dx = remaining[j].center.x - xi, dy = remaining[j].center.y - yi;
        const double d2 = dx * dx + dy * dy;
        const double sum = (ri + remaining[j].radius) * (1 + kEps);
        pair_scratch_[crossing] = static_cast<int32_t>(j);
        crossing += d2 <= sum * sum;
      }
      size_t inside = 0;
      for (size_t c = 0; c < crossing; ++c) {
        const LocalDisk& q = remaining[pair_scratch_[c]];
        const int n = CircleCrossings(remaining[i].center, ri, q.center, q.radius, xs);
        for (int k = 0; k < n; ++k) {
          point_scratch_[inside] = xs[k];
          inside += SquaredDistance(xs[k], s.center) <= cover2;
        }
      }
      for (size_t k = 0; k < inside; ++k) accept(point_scratch_[k]);
    }
    for (const LocalDisk& q : remaining) {
      const int n = CircleCrossings(s.center, s.radius, q.center, q.radius, xs);
      s_crossings[0] += n;
      for (int k = 0; k < n; ++k) accept(xs[k]);
    }
  } else {
    // (a) crossings of two remaining circles.
    for (size_t i = 0; i < remaining.size(); ++i) {
      for (size_t j = i + 1; j < remaining.size(); ++j) {
        const int n = CircleCrossings(remaining[i].center, remaining[i].radius, remaining[j].center,
                                      remaining[j].radius, xs);
        for (int k = 0; k < n; ++k) Consider(*v, xs[k], -1, -1, true, corners);
      }
    }
  }
  // (d) crossings on S's own circles; a circle without any crossing is wholly void or wholly
  // covered, and four points of it stand for it (the corner-free void of an isolated disk).
  for (size_t s = 0; s < removed.size() && removed.size() > 1; ++s) {
    for (const LocalDisk& q : remaining) {
      const int n = CircleCrossings(removed[s].center, removed[s].radius, q.center, q.radius, xs);
      s_crossings[s] += n;
      for (int k = 0; k < n; ++k) Consider(*v, xs[k], static_cast<int>(s), -1, true, corners);
    }
    for (size_t t = s + 1; t < removed.size(); ++t) {
      const int n = CircleCrossings(removed[s].center, removed[s].radius, removed[t].center,
                                    removed[t].radius, xs);
      s_crossings[s] += n;
      s_crossings[t] += n;
      for (int k = 0; k < n; ++k) {
        Consider(*v, xs[k], static_cast<int>(s), static_cast<int>(t), true, corners);
      }
    }
  }

  // (b), (c) and the boundary part of (d): only polygon edges and vertices near S.
  GatherBoundary(removed);
  for (const int32_t id : segment_scratch_) {
    const Segment2& seg = domain_.boundary()[id];
    for (const LocalDisk& q : remaining) {
      const int n = SegmentCrossings(seg, q.center, q.radius, xs);
      for (int k = 0; k < n; ++k) Consider(*v, xs[k], -1, -1, false, corners);
    }
    for (size_t s = 0; s < removed.size(); ++s) {
      const int n = SegmentCrossings(seg, removed[s].center, removed[s].radius, xs);
      s_crossings[s] += n;
      for (int k = 0; k < n; ++k) Consider(*v, xs[k], static_cast<int>(s), -1, false, corners);
    }
  }
  for (const Point2& p : vertex_scratch_) Consider(*v, p, -1, -1, false, corners);

  for (size_t s = 0; s < removed.size(); ++s) {
    if (s_crossings[s] != 0) continue;
    v->circle_points = true;
    const LocalDisk& d = removed[s];
    const Point2 ring[4] = {{d.center.x + d.radius, d.center.y},
                            {d.center.x, d.center.y + d.radius},
                            {d.center.x - d.radius, d.center.y},
                            {d.center.x, d.center.y - d.radius}};
    for (const Point2& x : ring) Consider(*v, x, static_cast<int>(s), -1, true, corners);
  }
}

void VoidCornerFinder::AddRemaining(LocalVoid* v, const LocalDisk& disk) const {
  v->remaining.push_back(disk);
  // Circle points of a crossing-free S circle may stop standing for it: start over.
  if (v->circle_points || v->removed.empty()) {
    ComputeCorners(v);
    return;
  }
  // A new disk only filters the old corners and adds the crossings on its own circle.
  PrepareTests(*v);
  std::vector<Point2>& corners = v->corners;
  corners.erase(std::remove_if(corners.begin(), corners.end(),
                               [&](Point2 c) { return StrictlyInside(c, disk); }),
                corners.end());
  Point2 xs[2];
  const size_t last = v->remaining.size() - 1;
  // The remaining circles the new one crosses, gathered without a branch (as in ComputeCorners).
  pair_scratch_.resize(last + 1);
  size_t crossing = 0;
  for (size_t i = 0; i < last; ++i) {
    const LocalDisk& q = v->remaining[i];
    const double dx = q.center.x - disk.center.x, dy = q.center.y - disk.center.y;
    const double sum = (q.radius + disk.radius) * (1 + kEps);
    pair_scratch_[crossing] = static_cast<int32_t>(i);
    crossing += dx * dx + dy * dy <= sum * sum;
  }
  for (size_t c = 0; c < crossing; ++c) {
    const LocalDisk& q = v->remaining[pair_scratch_[c]];
    const int n = CircleCrossings(q.center, q.radius, disk.center, disk.radius, xs);
    for (int k = 0; k < n; ++k) Consider(*v, xs[k], -1, -1, true, &corners);
  }
  for (size_t s = 0; s < v->removed.size(); ++s) {
    const LocalDisk& d = v->removed[s];
    const int n = CircleCrossings(d.center, d.radius, disk.center, disk.radius, xs);
    for (int k = 0; k < n; ++k) Consider(*v, xs[k], static_cast<int>(s), -1, true, &corners);
  }
  GatherBoundary(v->removed);
  for (const int32_t id : segment_scratch_) {
    const int n = SegmentCrossings(domain_.boundary()[id], disk.center, disk.radius, xs);
    for (int k = 0; k < n; ++k) Consider(*v, xs[k], -1, -1, false, &corners);
  }
}

bool VoidCornerFinder::CoversVoid(const LocalVoid& v, std::span<const LocalDisk> candidates,
                                  bool uniform) const {
  for (const Point2& c : v.corners) {
    bool covered = false;
    for (const LocalDisk& d : candidates) {
      if (StrictlyInside(c, d)) {
        covered = true;
        break;
      }
    }
    if (!covered) return false;
  }
  // One disk of the common radius covers a void component iff it covers its corners.
  if (uniform && candidates.size() == 1) return true;
  LocalVoid& rest = rest_scratch_;
  rest.reference = v.reference;
  rest.removed.assign(v.removed.begin(), v.removed.end());
  rest.remaining.assign(v.remaining.begin(), v.remaining.end());
  rest.remaining.insert(rest.remaining.end(), candidates.begin(), candidates.end());
  ComputeCorners(&rest);
  return rest.corners.empty();
}

}  // namespace disktune

#include "server/engine/analysis/point_set_distance.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace disktune {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A bucket grid over a point set for nearest-point queries, searched ring by ring until the
// ring's distance bound exceeds the best distance found. On the torus the cells wrap.
class NearestGrid {
 public:
  NearestGrid(const Domain& domain, Box2 box, std::span<const Point2> points)
      : domain_(domain), box_(box) {
    const double n = static_cast<double>(points.size());
    const double w = box.width(), h = box.height();
    // About two points a cell; a flat box (collinear points) still gets a row of cells.
    double cell = std::max({std::sqrt(2 * w * h / n), 2 * std::max(w, h) / n, kTinyLength});
    if (domain.periodic()) cell = std::max(cell, w / 4096);
    nx_ = std::clamp(static_cast<int>(std::ceil(w / cell)), 1, 1 << 16);
    ny_ = std::clamp(static_cast<int>(std::ceil(h / cell)), 1, 1 << 16);
    if (domain.periodic()) ny_ = nx_ = std::min(nx_, ny_);  // square cells on the square
    cw_ = w > 0 ? w / nx_ : 1;
    ch_ = h > 0 ? h / ny_ : 1;
    start_.assign(static_cast<size_t>(nx_) * ny_ + 1, 0);
    for (const Point2& p : points) ++start_[CellOf(p) + 1];
    for (size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    sorted_.resize(points.size());
    std::vector<int64_t> fill(start_.begin(), start_.end() - 1);
    for (const Point2& p : points) sorted_[fill[CellOf(p)]++] = p;
  }

  // The squared distance from q to the nearest point.
  double SquaredDistanceToNearest(Point2 q) const {
    const int cx = CellX(q), cy = CellY(q);
    // q's distances to its own cell's sides, for the ring bounds.
    const double left = q.x - (box_.lo.x + cx * cw_), right = box_.lo.x + (cx + 1) * cw_ - q.x;
    const double down = q.y - (box_.lo.y + cy * ch_), up = box_.lo.y + (cy + 1) * ch_ - q.y;
    const bool periodic = domain_.periodic();
    const int rings = periodic ? (std::max(nx_, ny_) + 1) / 2 : std::max(nx_, ny_);
    double best = kInf;
    for (int k = 0; k <= rings; ++k) {
      if (k > 0) {
        // Every cell outside the block of rings < k is at least this far from q.
        const double bound = std::max(0.0, std::min({left + (k - 1) * cw_, right + (k - 1) * cw_,
                                                     down + (k - 1) * ch_, up + (k - 1) * ch_}));
        if (best <= bound * bound) break;
      }
      for (int dy = -k; dy <= k; ++dy) {
        const bool edge_row = dy == -k || dy == k;
        for (int dx = -k; dx <= k; dx += edge_row ? 1 : 2 * k) {
          int x = cx + dx, y = cy + dy;
          if (periodic) {
            x = ((x % nx_) + nx_) % nx_;
            y = ((y % ny_) + ny_) % ny_;
          } else if (x < 0 || x >= nx_ || y < 0 || y >= ny_) {
            if (k == 0) break;
            continue;
          }
          const size_t c = static_cast<size_t>(y) * nx_ + x;
          for (int64_t i = start_[c]; i < start_[c + 1]; ++i) {
            best = std::min(best, domain_.SquaredDistance(q, sorted_[i]));
          }
          if (k == 0) break;
        }
      }
    }
    return best;
  }

 private:
  int CellX(Point2 p) const {
    return std::clamp(static_cast<int>((p.x - box_.lo.x) / cw_), 0, nx_ - 1);
  }
  int CellY(Point2 p) const {
    return std::clamp(static_cast<int>((p.y - box_.lo.y) / ch_), 0, ny_ - 1);
  }
  size_t CellOf(Point2 p) const { return static_cast<size_t>(CellY(p)) * nx_ + CellX(p); }

  const Domain& domain_;
  const Box2 box_;
  int nx_ = 1, ny_ = 1;
  double cw_ = 1, ch_ = 1;
  std::vector<int64_t> start_;
  std::vector<Point2> sorted_;
};

absl::Status CheckSet(std::span<const Point2> s, const char* name) {
  if (s.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("point set ", name, " is empty; distances need a point in each set"));
  }
  for (size_t i = 0; i < s.size(); ++i) {
    if (!std::isfinite(s[i].x) || !std::isfinite(s[i].y)) {
      return absl::InvalidArgumentError(
          absl::StrCat("point ", i, " of set ", name, " is not finite; give finite coordinates"));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<DirectedDistance> Directed(const Domain& domain, const Box2& box,
                                          const std::vector<Point2>& from,
                                          const std::vector<Point2>& to,
                                          const RunControl& control) {
  const NearestGrid grid(domain, box, to);
  double max2 = 0, sum2 = 0;
  for (size_t i = 0; i < from.size(); ++i) {
    if (control.ShouldStopAt(i)) return control.StopStatus();
    const double d2 = grid.SquaredDistanceToNearest(from[i]);
    max2 = std::max(max2, d2);
    sum2 += d2;
  }
  return DirectedDistance{std::sqrt(max2), std::sqrt(sum2 / from.size())};
}

}  // namespace

absl::StatusOr<PointSetDistance> ComputePointSetDistance(const Domain& domain,
                                                         std::span<const Point2> a,
                                                         std::span<const Point2> b,
                                                         const RunControl& control) {
  if (absl::Status s = CheckSet(a, "a"); !s.ok()) return s;
  if (absl::Status s = CheckSet(b, "b"); !s.ok()) return s;
  std::vector<Point2> pa(a.begin(), a.end()), pb(b.begin(), b.end());
  Box2 box = domain.bounding_box();
  if (domain.periodic()) {
    for (Point2& p : pa) p = domain.Wrap(p);
    for (Point2& p : pb) p = domain.Wrap(p);
  } else {
    // Points may lie outside D: the grid spans both sets so every query starts inside it.
    for (const auto* s : {&pa, &pb}) {
      for (const Point2& p : *s) {
        box.lo = {std::min(box.lo.x, p.x), std::min(box.lo.y, p.y)};
        box.hi = {std::max(box.hi.x, p.x), std::max(box.hi.y, p.y)};
      }
    }
  }
  if (control.ShouldStop()) return control.StopStatus();
  PointSetDistance d;
  const absl::StatusOr<DirectedDistance> ab = Directed(domain, box, pa, pb, control);
  if (!ab.ok()) return ab.status();
  const absl::StatusOr<DirectedDistance> ba = Directed(domain, box, pb, pa, control);
  if (!ba.ok()) return ba.status();
  d.a_to_b = *ab;
  d.b_to_a = *ba;
  d.hausdorff = std::max(ab->max, ba->max);
  const double na = static_cast<double>(pa.size()), nb = static_cast<double>(pb.size());
  d.rms = std::sqrt((ab->rms * ab->rms * na + ba->rms * ba->rms * nb) / (na + nb));
  const Box2& dbox = domain.bounding_box();
  d.diagonal = std::hypot(dbox.width(), dbox.height());
  return d;
}

}  // namespace disktune

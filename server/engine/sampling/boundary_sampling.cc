#include "server/engine/sampling/boundary_sampling.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <span>
#include <unordered_map>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "server/engine/base/random.h"

namespace disktune {
namespace {

// Pieces of edges are at most this many smallest radii long, so that a piece holds at most one
// edge sample (its disk covers the whole piece) and few uncovered intervals.
constexpr double kPieceLength = 0.5;
// Uncovered intervals shorter than this many smallest radii are dropped: their points lie within
// kEps of a disk already (the tolerance of guide section 2), and keeping them would only draw
// samples the predicates cannot tell from covered.
constexpr double kNegligible = 1e-10;
// More pieces than this are refused: the boundary is far too long for the smallest radius.
// (About 100 bytes a piece while sampling.)
constexpr double kMaxPieces = 16.0 * 1024 * 1024;

// The boundary's own stream: a seed's MPS stream (Xoshiro256PlusPlus) starts elsewhere; the
// re-spacing of edges (BoundarySamplingOptions) has another, so that it leaves the first draws
// as they were.
constexpr uint64_t kBoundaryStream = 0x6a09e667f3bcc908ULL;
constexpr uint64_t kRespacingStream = 0xbb67ae8584caa73bULL;
// Re-spaced sub-segments are drawn between (1 + kGapMargin) and (max - kGapMargin) radii at their
// middle, so that the radii at their ends (variable sizing changes them a little) rarely break
// the bounds; the exact checks come after.
constexpr double kGapMargin = 0.01;
// Draws of the sub-segment lengths before taking equal ones.
constexpr int kGapDraws = 64;

// A Fenwick tree of the uncovered lengths of the pieces: draws a piece with probability
// proportional to its uncovered length in O(log n).
class LengthTree {
 public:
  explicit LengthTree(size_t n) : tree_(n + 1, 0.0), value_(n, 0.0) {}
  void Set(size_t i, double v) {
    const double delta = v - value_[i];
    live_ += (v > 0 ? 1 : 0) - (value_[i] > 0 ? 1 : 0);
    value_[i] = v;
    total_ += delta;
    for (size_t k = i + 1; k < tree_.size(); k += k & (~k + 1)) tree_[k] += delta;
  }
  // Recomputes the sums from the values, dropping the round-off that updates accumulate.
  void Rebuild() {
    std::fill(tree_.begin(), tree_.end(), 0.0);
    total_ = 0;
    for (size_t i = 0; i < value_.size(); ++i) {
      total_ += value_[i];
      tree_[i + 1] += value_[i];
      const size_t parent = (i + 1) + ((i + 1) & (~(i + 1) + 1));
      if (parent < tree_.size()) tree_[parent] += tree_[i + 1];
    }
  }
  double total() const { return total_; }
  // Pieces with an uncovered part: the loop's exact stopping rule (the float total may not reach
  // 0 exactly).
  size_t live() const { return live_; }
  // The piece holding position u in [0, total), and u's offset in it.
  size_t Find(double* u) const {
    size_t pos = 0;
    size_t step = 1;
    while (step * 2 < tree_.size()) step *= 2;
    for (; step > 0; step /= 2) {
      if (pos + step < tree_.size() && tree_[pos + step] <= *u) {
        pos += step;
        *u -= tree_[pos];
      }
    }
    // Round-off in the sums may point past the last non-empty piece: step back to one.
    size_t i = std::min(pos, value_.size() - 1);
    while (i > 0 && value_[i] <= 0) --i;
    return i;
  }

 private:
  std::vector<double> tree_;
  std::vector<double> value_;
  double total_ = 0;
  size_t live_ = 0;
};

// Buckets of cell side `side` keyed by cell: local queries without a grid over the whole box.
class Buckets {
 public:
  explicit Buckets(double side) : side_(side) {}
  void Insert(Point2 p, int32_t id) { cells_[Key(Cell(p.x), Cell(p.y))].push_back(id); }
  // Calls f(id) for every id stored in a cell meeting the box of half-width `reach` around p.
  template <typename F>
  void ForEachNear(Point2 p, double reach, F&& f) const {
    const int64_t x0 = Cell(p.x - reach), x1 = Cell(p.x + reach);
    const int64_t y0 = Cell(p.y - reach), y1 = Cell(p.y + reach);
    for (int64_t y = y0; y <= y1; ++y) {
      for (int64_t x = x0; x <= x1; ++x) {
        const auto it = cells_.find(Key(x, y));
        if (it == cells_.end()) continue;
        for (const int32_t id : it->second) f(id);
      }
    }
  }

 private:
  int64_t Cell(double t) const { return static_cast<int64_t>(std::floor(t / side_)); }
  static int64_t Key(int64_t x, int64_t y) { return (x << 32) ^ (y & 0xffffffff); }
  double side_;
  std::unordered_map<int64_t, std::vector<int32_t>> cells_;
};

// The pieces the edges are cut into for a smallest radius r_min.
double PieceCount(const Domain& domain, double r_min) {
  const double piece_length = kPieceLength * r_min;
  double pieces = 0;
  for (const Segment2& e : domain.boundary())
    pieces += std::ceil(Distance(e.a, e.b) / piece_length);
  return pieces;
}

// Edge pieces and their uncovered parts, in the edge's arc length.
struct Piece {
  int32_t edge;   // index into Domain::boundary()
  Point2 a;       // the edge's start
  Vector2 u;      // the edge's unit direction
  Point2 middle;  // of the piece
  std::vector<std::pair<double, double>> uncovered;
};

double UncoveredLength(const Piece& piece) {
  double sum = 0;
  for (const auto& [lo, hi] : piece.uncovered) sum += hi - lo;
  return sum;
}

class BoundarySampler {
 public:
  BoundarySampler(const Domain& domain, const SizingFunction& sizing, uint64_t seed,
                  const BoundarySamplingOptions& options)
      : domain_(domain),
        sizing_(sizing),
        options_(options),
        random_(seed ^ kBoundaryStream),
        respacing_random_(seed ^ kRespacingStream),
        r_min_(sizing.min_radius()),
        r_max_(sizing.max_radius()),
        pinned_buckets_(sizing.max_radius()),
        piece_buckets_(sizing.max_radius()) {}

  absl::StatusOr<BoundarySampling> Run() {
    const double pieces = PieceCount(domain_, r_min_);
    const double piece_length = kPieceLength * r_min_;
    if (!(pieces <= kMaxPieces)) {
      return absl::ResourceExhaustedError(absl::StrCat(
          "boundary sampling would need ", pieces, " edge pieces: the smallest radius ", r_min_,
          " is too small for a boundary this long; use a larger radius"));
    }
    for (size_t edge = 0; edge < domain_.boundary().size(); ++edge) {
      const Segment2& e = domain_.boundary()[edge];
      const double length = Distance(e.a, e.b);
      const Vector2 u = (1 / length) * (e.b - e.a);
      const int n = std::max(1, static_cast<int>(std::ceil(length / piece_length)));
      for (int k = 0; k < n; ++k) {
        const double lo = length * k / n, hi = k + 1 == n ? length : length * (k + 1) / n;
        Piece piece{static_cast<int32_t>(edge), e.a, u, e.a + (0.5 * (lo + hi)) * u, {{lo, hi}}};
        piece_buckets_.Insert(piece.middle, static_cast<int32_t>(pieces_.size()));
        pieces_.push_back(std::move(piece));
      }
    }
    piece_half_ = 0.5 * piece_length;

    BoundarySampling result;
    for (const Polygon& polygon : domain_.polygons()) {
      for (const Ring& ring : polygon.rings) {
        for (const Point2& v : ring) {
          if (Uncovered(v)) {
            Pin(v, -1);
            ++result.vertex_count;
          } else {
            ++result.skipped_vertex_count;
          }
        }
      }
    }

    LengthTree tree(pieces_.size());
    for (size_t i = 0; i < pieces_.size(); ++i) tree.Set(i, UncoveredLength(pieces_[i]));
    changed_ = [&tree, this](int32_t i) {
      tree.Set(static_cast<size_t>(i), UncoveredLength(pieces_[i]));
    };
    int misses = 0;
    int stale = 0;
    while (tree.live() > 0) {
      double u = random_.Uniform() * tree.total();
      size_t i = tree.Find(&u);
      if (pieces_[i].uncovered.empty()) {
        // Round-off in the running sums pointed at an empty piece: recompute them; should that
        // not do, take the first piece left (a measure-zero event: no bias worth the name).
        if (++stale == 1) {
          tree.Rebuild();
          continue;
        }
        i = 0;
        while (pieces_[i].uncovered.empty()) ++i;
        u = 0;
      }
      stale = 0;
      Piece& piece = pieces_[i];
      size_t k = 0;
      while (k + 1 < piece.uncovered.size() &&
             u >= piece.uncovered[k].second - piece.uncovered[k].first) {
        u -= piece.uncovered[k].second - piece.uncovered[k].first;
        ++k;
      }
      auto& [lo, hi] = piece.uncovered[k];
      const double t = std::clamp(lo + u, lo, hi);
      const Point2 x = piece.a + t * piece.u;
      if (Uncovered(x)) {
        Pin(x, piece.edge);
        misses = 0;
        continue;
      }
      // Only round-off at an interval's end gets here (the interval excludes every disk's
      // interior): after repeated misses, drop the interval rather than loop.
      if (++misses > 64) {
        piece.uncovered.erase(piece.uncovered.begin() + static_cast<ptrdiff_t>(k));
        tree.Set(i, UncoveredLength(piece));
        misses = 0;
      }
    }
    if (options_.max_subsegment_radii > 0) {
      result.centers = Respaced(options_.max_subsegment_radii);
    } else {
      result.centers = std::move(pinned_);
    }
    return result;
  }

 private:
  double Radius(Point2 p) const { return sizing_.Radius(p); }

  // x may take a pinned centre: it lies inside no pinned disk (|x - p_j| >= r_j).
  bool Uncovered(Point2 x) const {
    bool uncovered = true;
    pinned_buckets_.ForEachNear(x, r_max_, [&](int32_t j) {
      if (uncovered && SquaredDistance(x, pinned_[j]) < pinned_radius_[j] * pinned_radius_[j]) {
        uncovered = false;
      }
    });
    return uncovered;
  }

  // Pins a disk at p (on boundary edge `edge`, -1 for a polygon vertex) and removes its interior
  // from every piece it reaches.
  void Pin(Point2 p, int32_t edge) {
    const double r = Radius(p);
    pinned_buckets_.Insert(p, static_cast<int32_t>(pinned_.size()));
    pinned_.push_back(p);
    pinned_radius_.push_back(r);
    pinned_edge_.push_back(edge);
    piece_buckets_.ForEachNear(p, r + piece_half_, [&](int32_t i) {
      Piece& piece = pieces_[i];
      const Vector2 d = p - piece.a;
      const double along = Dot(d, piece.u);
      const double across = Cross(piece.u, d);
      if (across * across >= r * r) return;
      const double half = std::sqrt(r * r - across * across);
      const double c0 = along - half, c1 = along + half;  // the open chord inside the disk
      std::vector<std::pair<double, double>> kept;
      bool cut = false;
      for (const auto& [lo, hi] : piece.uncovered) {
        if (hi <= c0 || lo >= c1) {
          kept.emplace_back(lo, hi);
          continue;
        }
        cut = true;
        if (c0 - lo > kNegligible * r_min_) kept.emplace_back(lo, c0);
        if (hi - c1 > kNegligible * r_min_) kept.emplace_back(c1, hi);
      }
      if (!cut) return;
      piece.uncovered = std::move(kept);
      if (changed_) changed_(i);
    });
  }

  // Whether p is a pinned polygon vertex.
  bool PinnedVertex(Point2 p) const {
    bool found = false;
    pinned_buckets_.ForEachNear(
        p, 0, [&](int32_t j) { found = found || (pinned_edge_[j] < 0 && pinned_[j] == p); });
    return found;
  }

  // The arc length along e (from e.a, unit direction u, length `length`) at which the integral of
  // dt / r(t) reaches each of `targets` (increasing, in radii), by the midpoint rule in steps of
  // half the smallest radius: with variable sizing r changes by at most that much times its
  // slope within a step. Also returns the whole integral in *total when `targets` is empty.
  std::vector<double> ArcAtRadii(Point2 a, Vector2 u, double length,
                                 std::span<const double> targets, double* total) const {
    std::vector<double> arcs;
    const bool uniform = sizing_.uniform();
    const int steps =
        uniform ? 1 : std::max(1, static_cast<int>(std::ceil(length / (0.5 * r_min_))));
    const double h = length / steps;
    double tau = 0;
    size_t next = 0;
    for (int k = 0; k < steps; ++k) {
      const double r = Radius(a + ((k + 0.5) * h) * u);
      const double step_tau = h / r;
      while (next < targets.size() && targets[next] <= tau + step_tau) {
        arcs.push_back(k * h + (targets[next] - tau) * r);
        ++next;
      }
      tau += step_tau;
    }
    if (total != nullptr) *total = tau;
    return arcs;
  }

  // Draws n sub-segment lengths in radii summing to `tau`, each within [lo, hi]: uniform excess
  // shares, else (after kGapDraws tries) equal lengths, which n was chosen to allow.
  std::vector<double> GapLengths(int n, double tau, double lo, double hi) {
    std::vector<double> gaps(static_cast<size_t>(n));
    const double excess = tau - n * lo;
    for (int draw = 0; draw < kGapDraws; ++draw) {
      double sum = 0;
      for (double& g : gaps) sum += (g = respacing_random_.Uniform());
      if (!(sum > 0)) continue;
      bool ok = true;
      for (double& g : gaps) {
        g = lo + excess * g / sum;
        ok = ok && g <= hi;
      }
      if (ok) return gaps;
    }
    std::fill(gaps.begin(), gaps.end(), tau / n);
    return gaps;
  }

  // x may take a re-spaced edge sample: no live pinned disk other than `replaced` conflicts with
  // it (|x - p_j| >= min(r_x, r_j)).
  bool Free(Point2 x, double r, std::span<const int32_t> replaced,
            const std::vector<bool>& alive) const {
    bool free = true;
    pinned_buckets_.ForEachNear(x, r_max_, [&](int32_t j) {
      if (!free || !alive[j]) return;
      if (std::find(replaced.begin(), replaced.end(), j) != replaced.end()) return;
      const double rj = std::min(r, pinned_radius_[j]);
      if (SquaredDistance(x, pinned_[j]) < rj * rj) free = false;
    });
    return free;
  }

  // Whether the part of edge f inside disk (o, r_o) is covered by the live pinned disks other
  // than `replaced`, and by `fresh` (not yet pinned): what a re-spaced edge must leave covered on
  // the other edges its old samples reached (a narrow slot's far side, a flat corner's neighbour).
  bool StillCovered(int32_t f, Point2 o, double r_o, std::span<const int32_t> replaced,
                    std::span<const Point2> fresh, const std::vector<bool>& alive) const {
    const Segment2& edge = domain_.boundary()[f];
    const double length = Distance(edge.a, edge.b);
    const Vector2 u = (1 / length) * (edge.b - edge.a);
    const auto chord = [&](Point2 p, double r, double* c0, double* c1) {
      const double across = Cross(u, p - edge.a);
      if (across * across >= r * r) return false;
      const double half = std::sqrt(r * r - across * across);
      const double along = Dot(p - edge.a, u);
      *c0 = std::max(0.0, along - half);
      *c1 = std::min(length, along + half);
      return *c0 < *c1;
    };
    double lo = 0, hi = 0;
    if (!chord(o, r_o, &lo, &hi)) return true;
    std::vector<std::pair<double, double>> chords;
    double c0 = 0, c1 = 0;
    pinned_buckets_.ForEachNear(o, r_o + r_max_, [&](int32_t j) {
      if (!alive[j] || std::find(replaced.begin(), replaced.end(), j) != replaced.end()) return;
      if (chord(pinned_[j], pinned_radius_[j], &c0, &c1)) chords.emplace_back(c0, c1);
    });
    for (const Point2 p : fresh) {
      if (chord(p, Radius(p), &c0, &c1)) chords.emplace_back(c0, c1);
    }
    std::sort(chords.begin(), chords.end());
    double reached = lo;
    for (const auto& [a, b] : chords) {
      if (reached >= hi) break;
      if (a > reached) return false;
      reached = std::max(reached, b);
    }
    return reached >= hi;
  }

  // New edge samples for edge e (the ones now there: `mine`, sorted along it) with every
  // sub-segment between 1 and max_radii radii, conflict-free, and leaving every boundary point
  // covered; empty when none are found. The lengths are drawn in radii at their middle; variable
  // sizing makes the ends' radii differ a little, so a draw that breaks the bound exactly is
  // tried again with a tighter one.
  std::vector<Point2> RespacedEdge(int32_t e, double max_radii, std::span<const int32_t> mine,
                                   const std::vector<bool>& alive) {
    const Point2 a = domain_.boundary()[e].a, b = domain_.boundary()[e].b;
    const double length = Distance(a, b);
    const Vector2 u = (1 / length) * (b - a);
    double tau = 0;
    ArcAtRadii(a, u, length, {}, &tau);
    const double lo = 1 + kGapMargin;
    constexpr int kTightenings = 6;
    for (int attempt = 0; attempt < kTightenings; ++attempt) {
      const double hi = max_radii - kGapMargin * (1 + 3 * attempt);
      if (!(hi > lo)) break;
      const int n_min = static_cast<int>(std::ceil(tau / hi));
      const int n_max = static_cast<int>(std::floor(tau / lo));
      if (n_min > n_max || n_min < 2) continue;
      const int n = std::clamp(static_cast<int>(mine.size()) + 1, n_min, n_max);
      const std::vector<double> gaps = GapLengths(n, tau, lo, hi);
      std::vector<double> targets;
      double sum = 0;
      for (int k = 0; k + 1 < n; ++k) targets.push_back(sum += gaps[k]);
      const std::vector<double> arcs = ArcAtRadii(a, u, length, targets, nullptr);
      if (arcs.size() != targets.size()) continue;
      std::vector<Point2> fresh;
      for (const double t : arcs) fresh.push_back(a + std::clamp(t, 0.0, length) * u);
      // The exact checks: each sub-segment conflict-free, covered by its two disks and within
      // the bound; every new point free of the other pinned disks.
      bool ok = true;
      Point2 previous = a;
      for (size_t k = 0; ok && k <= fresh.size(); ++k) {
        const Point2 p = k < fresh.size() ? fresh[k] : b;
        const double rp = Radius(previous), rq = Radius(p);
        const double d = Distance(previous, p);
        ok = d >= std::min(rp, rq) && d < rp + rq && d <= max_radii * std::min(rp, rq);
        if (ok && k < fresh.size()) ok = Free(p, rq, mine, alive);
        previous = p;
      }
      if (!ok) continue;
      // What the old samples covered on other edges stays covered.
      std::vector<int32_t> near;
      for (size_t k = 0; ok && k < mine.size(); ++k) {
        const Point2 o = pinned_[mine[k]];
        const double r_o = pinned_radius_[mine[k]];
        domain_.EdgesNear(Box2{{o.x - r_o, o.y - r_o}, {o.x + r_o, o.y + r_o}}, &near);
        for (const int32_t f : near) {
          if (f != e && !StillCovered(f, o, r_o, mine, fresh, alive)) {
            ok = false;
            break;
          }
        }
      }
      if (ok) return fresh;
    }
    return {};
  }

  // The pinned points after re-spacing every edge that has a sub-segment longer than
  // `max_radii` radii and pinned vertices at both ends (see BoundarySamplingOptions).
  std::vector<Point2> Respaced(double max_radii) {
    const std::vector<Segment2>& edges = domain_.boundary();
    std::vector<std::vector<int32_t>> on_edge(edges.size());
    for (size_t i = 0; i < pinned_.size(); ++i) {
      if (pinned_edge_[i] >= 0) on_edge[pinned_edge_[i]].push_back(static_cast<int32_t>(i));
    }
    std::vector<bool> alive(pinned_.size(), true);
    for (size_t e = 0; e < edges.size(); ++e) {
      const Point2 a = edges[e].a, b = edges[e].b;
      const Vector2 u = b - a;
      std::vector<int32_t>& mine = on_edge[e];
      std::sort(mine.begin(), mine.end(), [&](int32_t i, int32_t j) {
        return Dot(pinned_[i] - a, u) < Dot(pinned_[j] - a, u);
      });
      // Whether a sub-segment of the chain a, mine..., b is too long.
      bool too_long = false;
      Point2 previous = a;
      for (size_t k = 0; k <= mine.size(); ++k) {
        const Point2 p = k < mine.size() ? pinned_[mine[k]] : b;
        const double r = std::min(Radius(previous), Radius(p));
        too_long = too_long || Distance(previous, p) > max_radii * r;
        previous = p;
      }
      if (!too_long || !PinnedVertex(a) || !PinnedVertex(b)) continue;
      const std::vector<Point2> fresh =
          RespacedEdge(static_cast<int32_t>(e), max_radii, mine, alive);
      if (fresh.empty()) continue;
      for (const int32_t i : mine) alive[i] = false;
      mine.clear();
      for (const Point2 p : fresh) {
        const int32_t id = static_cast<int32_t>(pinned_.size());
        pinned_buckets_.Insert(p, id);
        pinned_.push_back(p);
        pinned_radius_.push_back(Radius(p));
        pinned_edge_.push_back(static_cast<int32_t>(e));
        alive.push_back(true);
        mine.push_back(id);
      }
    }
    std::vector<Point2> kept;
    for (size_t i = 0; i < pinned_.size(); ++i) {
      if (alive[i]) kept.push_back(pinned_[i]);
    }
    return kept;
  }

  const Domain& domain_;
  const SizingFunction& sizing_;
  const BoundarySamplingOptions options_;
  SplitMix64 random_;
  SplitMix64 respacing_random_;
  const double r_min_, r_max_;
  double piece_half_ = 0;
  std::vector<Point2> pinned_;
  std::vector<double> pinned_radius_;
  std::vector<int32_t> pinned_edge_;  // -1 for a polygon vertex
  Buckets pinned_buckets_;
  std::vector<Piece> pieces_;
  Buckets piece_buckets_;
  std::function<void(int32_t)> changed_;
};

}  // namespace

double EstimateBoundaryDiskCount(const Domain& domain, const SizingFunction& bound_sizing) {
  double perimeter = 0;
  for (const Segment2& e : domain.boundary()) perimeter += Distance(e.a, e.b);
  return perimeter / bound_sizing.min_radius() + static_cast<double>(domain.boundary().size());
}

double EstimateBoundarySamplingWork(const Domain& domain, const SizingFunction& bound_sizing) {
  constexpr double kVisitsPerPiece = 10;  // see the header
  return kVisitsPerPiece * PieceCount(domain, bound_sizing.min_radius());
}

absl::StatusOr<BoundarySampling> SampleBoundary(const Domain& domain,
                                                const SizingFunction& bound_sizing, uint64_t seed,
                                                const BoundarySamplingOptions& options) {
  if (domain.periodic()) {
    return absl::InvalidArgumentError(
        "boundary sampling needs a polygon domain: the torus has no boundary");
  }
  if (!(bound_sizing.min_radius() > 0) ||
      !(bound_sizing.max_radius() >= bound_sizing.min_radius())) {
    return absl::FailedPreconditionError("the sizing function is not bound to the domain");
  }
  const double max_radii = options.max_subsegment_radii;
  static_assert(kMinMaxSubsegmentRadii >= 1 + 2 * kGapMargin);
  if (!(max_radii == 0 ||
        (max_radii >= kMinMaxSubsegmentRadii && max_radii <= kMaxMaxSubsegmentRadii))) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the longest boundary sub-segment must be 0 (as sampled) or in [", kMinMaxSubsegmentRadii,
        ", ", kMaxMaxSubsegmentRadii, "] radii, not ", max_radii));
  }
  BoundarySampler sampler(domain, bound_sizing, seed, options);
  return sampler.Run();
}

absl::StatusOr<Packing> SampleBoundaryConformingPacking(
    const Domain& domain, const SizingFunction& bound_sizing, uint64_t seed,
    const RunControl& control, const MpsOptions& options,
    const BoundarySamplingOptions& boundary_options) {
  absl::StatusOr<BoundarySampling> boundary =
      SampleBoundary(domain, bound_sizing, seed, boundary_options);
  if (!boundary.ok()) return boundary.status();
  if (control.ShouldStop()) return control.StopStatus();
  return SampleMaximalPoissonDisks(domain, bound_sizing, boundary->centers, seed, control, options);
}

std::vector<Segment2> BoundarySubsegments(const Domain& domain, std::span<const Point2> pinned) {
  std::vector<Segment2> segments;
  for (const auto& [i, j] : BoundarySubsegmentIndices(domain, pinned)) {
    segments.push_back({pinned[i], pinned[j]});
  }
  return segments;
}

std::vector<std::pair<int32_t, int32_t>> BoundarySubsegmentDisks(const Packing& packing) {
  std::vector<Point2> pinned;
  std::vector<int32_t> disk;  // pinned index -> disk index
  for (int32_t i = 0; i < packing.size(); ++i) {
    if (!packing.pinned(i)) continue;
    pinned.push_back(packing.center(i));
    disk.push_back(i);
  }
  std::vector<std::pair<int32_t, int32_t>> segments =
      BoundarySubsegmentIndices(packing.domain(), pinned);
  for (auto& [a, b] : segments) a = disk[a], b = disk[b];
  return segments;
}

std::vector<std::pair<int32_t, int32_t>> BoundarySubsegmentIndices(const Domain& domain,
                                                                   std::span<const Point2> pinned) {
  std::vector<std::pair<int32_t, int32_t>> segments;
  if (domain.periodic() || pinned.empty()) return segments;
  const Box2& box = domain.bounding_box();
  const double size = std::max(box.width(), box.height());
  const double tol = kOnBoundarySlack * size;
  double perimeter = 0;
  for (const Segment2& e : domain.boundary()) perimeter += Distance(e.a, e.b);
  // Cells about the mean spacing of the pinned points: a few points a cell.
  const double side = std::max(perimeter / static_cast<double>(pinned.size()), kBoxPad * size);
  Buckets buckets(side);
  for (size_t i = 0; i < pinned.size(); ++i) buckets.Insert(pinned[i], static_cast<int32_t>(i));

  std::vector<std::pair<double, int32_t>> on_edge;
  std::vector<int32_t> chain;
  for (const Polygon& polygon : domain.polygons()) {
    for (const Ring& ring : polygon.rings) {
      chain.clear();
      for (size_t v = 0; v < ring.size(); ++v) {
        const Point2 a = ring[v], b = ring[(v + 1) % ring.size()];
        const double length = Distance(a, b);
        const Vector2 u = (1 / length) * (b - a);
        on_edge.clear();
        // Walk the edge in steps of a cell, looking at the cells around each step.
        const int steps = static_cast<int>(std::ceil(length / side));
        for (int s = 0; s <= steps; ++s) {
          const Point2 q = a + (length * s / std::max(steps, 1)) * u;
          buckets.ForEachNear(q, side, [&](int32_t j) {
            const Vector2 d = pinned[j] - a;
            const double along = Dot(d, u);
            if (along < -tol || along > length + tol) return;
            if (std::abs(Cross(u, d)) > tol) return;
            on_edge.emplace_back(along, j);
          });
        }
        std::sort(on_edge.begin(), on_edge.end());
        for (const auto& [along, j] : on_edge) {
          if (!chain.empty() && (chain.back() == j || pinned[chain.back()] == pinned[j])) continue;
          chain.push_back(j);
        }
      }
      while (chain.size() > 1 && pinned[chain.back()] == pinned[chain.front()]) chain.pop_back();
      if (chain.size() < 2) continue;
      for (size_t k = 0; k + 1 < chain.size(); ++k) {
        segments.emplace_back(chain[k], chain[k + 1]);
      }
      if (chain.size() > 2) segments.emplace_back(chain.back(), chain.front());
    }
  }
  return segments;
}

}  // namespace disktune

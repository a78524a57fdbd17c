#include "server/engine/sampling/boundary_sampling.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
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

// The boundary's own stream: a seed's MPS stream (Xoshiro256PlusPlus) starts elsewhere.
constexpr uint64_t kBoundaryStream = 0x6a09e667f3bcc908ULL;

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
  BoundarySampler(const Domain& domain, const SizingFunction& sizing, uint64_t seed)
      : domain_(domain),
        sizing_(sizing),
        random_(seed ^ kBoundaryStream),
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
    for (const Segment2& e : domain_.boundary()) {
      const double length = Distance(e.a, e.b);
      const Vector2 u = (1 / length) * (e.b - e.a);
      const int n = std::max(1, static_cast<int>(std::ceil(length / piece_length)));
      for (int k = 0; k < n; ++k) {
        const double lo = length * k / n, hi = k + 1 == n ? length : length * (k + 1) / n;
        Piece piece{e.a, u, e.a + (0.5 * (lo + hi)) * u, {{lo, hi}}};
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
            Pin(v);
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
        Pin(x);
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
    result.centers = std::move(pinned_);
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

  // Pins a disk at p and removes its interior from every piece it reaches.
  void Pin(Point2 p) {
    const double r = Radius(p);
    pinned_buckets_.Insert(p, static_cast<int32_t>(pinned_.size()));
    pinned_.push_back(p);
    pinned_radius_.push_back(r);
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

  const Domain& domain_;
  const SizingFunction& sizing_;
  SplitMix64 random_;
  const double r_min_, r_max_;
  double piece_half_ = 0;
  std::vector<Point2> pinned_;
  std::vector<double> pinned_radius_;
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
                                                const SizingFunction& bound_sizing, uint64_t seed) {
  if (domain.periodic()) {
    return absl::InvalidArgumentError(
        "boundary sampling needs a polygon domain: the torus has no boundary");
  }
  if (!(bound_sizing.min_radius() > 0) ||
      !(bound_sizing.max_radius() >= bound_sizing.min_radius())) {
    return absl::FailedPreconditionError("the sizing function is not bound to the domain");
  }
  BoundarySampler sampler(domain, bound_sizing, seed);
  return sampler.Run();
}

absl::StatusOr<Packing> SampleBoundaryConformingPacking(const Domain& domain,
                                                        const SizingFunction& bound_sizing,
                                                        uint64_t seed, const RunControl& control,
                                                        const MpsOptions& options) {
  absl::StatusOr<BoundarySampling> boundary = SampleBoundary(domain, bound_sizing, seed);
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
  const double tol = 1e-11 * size;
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

#include "server/engine/sampling/maximal_poisson_disk_sampling.h"

#include <sys/mman.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <new>
#include <numbers>
#include <thread>
#include <unordered_map>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "server/engine/base/random.h"
#include "server/engine/base/run_parts.h"

namespace disktune {
namespace {

// MPS of a uniform radius on the unit torus jams near this area fraction (guide section 3).
constexpr double kMpsDensity = 0.547;
// Base grids larger than this are refused: they would cost far more memory than the disks.
constexpr double kMaxBaseCells = 256.0 * 1024 * 1024;
// A centre is stored as its offset in its base cell in units of 2^-32 of the cell side, x in the
// high half and y in the low half. Darts are drawn on that lattice, so the code is exact, and a
// cell takes 8 bytes: the grid of 10^6 disks stays near the caches.
constexpr uint64_t kEmpty = std::numeric_limits<uint64_t>::max();
constexpr double kLattice = 0x1.0p-32;

// Large arrays on 2 MiB pages where the kernel allows it (transparent huge pages in madvise
// mode): the darts read the grid at random, and with 4 KiB pages most reads of a 10^6-disk grid
// would also miss the TLB.
template <typename T>
struct HugePageAllocator {
  using value_type = T;
  HugePageAllocator() = default;
  template <typename U>
  HugePageAllocator(const HugePageAllocator<U>&) {}
  static constexpr size_t kHuge = size_t{2} << 20;
  // Large arrays are mapped directly, 2 MiB aligned: through malloc they would come from a heap
  // fragmented by earlier work (glibc raises its mmap threshold after large frees), and a
  // long-lived server would sample slower than a fresh process.
  T* allocate(size_t n) {
    const size_t bytes = n * sizeof(T);
    if (bytes < 2 * kHuge) return static_cast<T*>(::operator new(bytes));
    const size_t mapped = Rounded(bytes) + kHuge;
    void* p = mmap(nullptr, mapped, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    // Keep the aligned part, return the slack on both sides.
    const auto base = reinterpret_cast<uintptr_t>(p);
    const uintptr_t aligned = (base + kHuge - 1) / kHuge * kHuge;
    if (aligned > base) munmap(p, aligned - base);
    const uintptr_t end = base + mapped, aligned_end = aligned + Rounded(bytes);
    if (end > aligned_end) munmap(reinterpret_cast<void*>(aligned_end), end - aligned_end);
    madvise(reinterpret_cast<void*>(aligned), Rounded(bytes), MADV_HUGEPAGE);  // advice only
    return reinterpret_cast<T*>(aligned);
  }
  void deallocate(T* p, size_t n) {
    const size_t bytes = n * sizeof(T);
    if (bytes < 2 * kHuge) {
      ::operator delete(p);
    } else {
      munmap(p, Rounded(bytes));
    }
  }
  static size_t Rounded(size_t bytes) { return (bytes + kHuge - 1) / kHuge * kHuge; }
  friend bool operator==(const HugePageAllocator&, const HugePageAllocator&) { return true; }
};
template <typename T>
using HugeVector = std::vector<T, HugePageAllocator<T>>;

// An active cell of the flat quadtree at the current level: integer coordinates in units of the
// level's cell side. The top bit of y marks cells that cross the domain boundary; x == kDead marks
// a cell found covered during the level (compacted away later, keeping the order). Coordinates
// are 32-bit while a level's coordinates fit below the top bit (8 bytes a cell: level 0 has a
// cell a disk or so), 64-bit below that: the deep levels that slivers between disks need hold few
// cells, but on a grid of 3,790 cells a side 32 bits end at level 19.
template <typename Coord>
struct LevelCell {
  static constexpr Coord kBoundaryBit = Coord{1} << (std::numeric_limits<Coord>::digits - 1);
  static constexpr Coord kDead = std::numeric_limits<Coord>::max();
  Coord x;
  Coord y;
  bool dead() const { return x == kDead; }
  bool boundary() const { return (y & kBoundaryBit) != 0; }
  Coord row() const { return y & ~kBoundaryBit; }
};
using NarrowCell = LevelCell<uint32_t>;
using WideCell = LevelCell<uint64_t>;

// The last level: its cells have a diagonal of r_min 2^-30 < kEps r_min, so a dart covered by a
// disk proves the whole cell covered within the tolerance, and every dart retires its cell.
constexpr int FinalLevel() {
  int level = 0;
  for (double diagonal = 1; diagonal > kEps; diagonal /= 2) ++level;
  return level;
}
constexpr int kFinalLevel = FinalLevel();
static_assert(kFinalLevel < 32, "darts need a lattice bit below the final level's cells");

// The sampler keeps its own grid of base cells of side <= r_min / sqrt(2), so that a cell holds
// at most one centre, stored inline as a code (no indirection in the hot loops). The grid has a
// halo of `reach` cells on every side: on the torus the halo holds the codes of the centres near
// the opposite edges, whose positions then come out shifted by the period, so neighbour scans
// never wrap; for polygons it stays empty.
class Sampler {
 public:
  Sampler(const Domain& domain, const SizingFunction& sizing, uint64_t seed,
          const RunControl& control, const MpsOptions& options)
      : domain_(domain),
        sizing_(sizing),
        control_(control),
        options_(options),
        random_(seed),
        periodic_(domain.periodic()),
        uniform_(sizing.uniform()),
        r_min_(sizing.min_radius()),
        r_max_(sizing.max_radius()),
        threads_(options.threads > 0
                     ? options.threads
                     : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()))) {}

  absl::StatusOr<Packing> Run(std::span<const Point2> pinned) {
    if (absl::Status s = InitGrid(); !s.ok()) return s;
    if (absl::Status s = AddPinned(pinned); !s.ok()) return s;
    estimate_ = std::max(1.0, EstimateMpsDiskCount(domain_, sizing_));
    // Levels until no cell is left: at the final level every dart retires its cell.
    for (level_ = 0;; ++level_) {
      side_ = std::ldexp(base_side_, -level_);
      const bool wide = level_ > max_narrow_level_;
      if (absl::Status s = wide ? ThrowDarts(wide_) : ThrowDarts(narrow_); !s.ok()) return s;
      if (live_ == 0) break;
      absl::Status s;
      if (wide) {
        s = Refine(wide_, &wide_);
      } else if (level_ + 1 > max_narrow_level_) {
        s = Refine(narrow_, &wide_);
        narrow_ = {};
      } else {
        s = Refine(narrow_, &narrow_);
      }
      if (!s.ok()) return s;
    }
    // The packing in grid order: neighbours in space are neighbours in memory, which the
    // verifier and the tuning phases profit from.
    Packing packing(domain_, sizing_);
    packing.Reserve(static_cast<size_t>(disk_count_));
    const bool any_pinned = !exact_cells_.empty();
    for (int y = 0; y < ny_; ++y) {
      const uint64_t* row = &cell_code_[BaseOf(0, y).index];
      for (int x = 0; x < nx_; ++x) {
        if (row[x] == kEmpty) continue;
        if (!any_pinned) {
          packing.Add(Center(row[x], x, y));
          continue;
        }
        const auto it = exact_cells_.find(BaseOf(x, y).index);
        if (it == exact_cells_.end()) {
          packing.Add(Center(row[x], x, y));
        } else if (it->second.pinned) {
          packing.AddPinned(it->second.center);  // the exact position, not the grid's code
        } else {
          packing.Add(it->second.center);
        }
      }
    }
    control_.Report({"sampling", packing.size(), 1.0});
    return packing;
  }

 private:
  struct BaseCell {
    int x, y;
    size_t index;  // in the padded grid
  };
  struct Offset {
    int linear;  // in the padded grid
    int dx, dy;
  };
  // An occupied cell near a query, with its centre (shifted to the copy nearest the query).
  struct Neighbour {
    size_t index;
    Point2 center;
  };

  absl::Status InitGrid() {
    const Box2& box = domain_.bounding_box();
    base_side_ = r_min_ / std::numbers::sqrt2;
    const double cells = EstimateMpsGridCells(domain_, sizing_);
    if (!(cells <= kMaxBaseCells)) {
      return absl::ResourceExhaustedError(
          absl::StrCat("sampling would need a grid of ", cells, " cells: the smallest radius ",
                       r_min_, " is too small for a domain of ", box.width(), " x ", box.height()));
    }
    origin_ = box.lo;
    if (periodic_) {
      // The cells must tile the torus exactly: shrink them to a whole number a side.
      nx_ = ny_ = std::max(1, static_cast<int>(std::ceil(box.width() / base_side_)));
      base_side_ = box.width() / nx_;
      period_ = box.width();
    } else {
      nx_ = std::max(1, static_cast<int>(std::ceil(box.width() / base_side_)));
      ny_ = std::max(1, static_cast<int>(std::ceil(box.height() / base_side_)));
    }
    halo_ = static_cast<int>(std::ceil(r_max_ / base_side_));
    stride_ = nx_ + 2 * halo_;
    const size_t padded = static_cast<size_t>(stride_) * (ny_ + 2 * halo_);
    cell_code_.assign(padded, kEmpty);
    fresh_.assign((padded + 63) / 64, 0);
    if (!uniform_) cell_radius_.assign(padded, 0.0);
    // The cells that may hold a centre within r_max of a point in the central cell, nearest first
    // so that a conflict is usually found in the first few.
    std::vector<std::pair<double, Offset>> offsets;
    for (int dy = -halo_; dy <= halo_; ++dy) {
      for (int dx = -halo_; dx <= halo_; ++dx) {
        const double gx = std::max(std::abs(dx) - 1, 0) * base_side_;
        const double gy = std::max(std::abs(dy) - 1, 0) * base_side_;
        const double gap2 = gx * gx + gy * gy;
        if (gap2 < r_max_ * r_max_) {
          offsets.push_back({gap2 + 1e-3 * base_side_ * base_side_ * (dx * dx + dy * dy),
                             {dy * stride_ + dx, dx, dy}});
        }
      }
    }
    std::stable_sort(offsets.begin(), offsets.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    for (const auto& entry : offsets) offsets_.push_back(entry.second);

    // Narrow cells while a level's coordinates (n 2^level) stay below their top bit.
    max_narrow_level_ = 0;
    while (max_narrow_level_ < std::min(kFinalLevel, options_.max_narrow_level) &&
           std::ldexp(static_cast<double>(std::max(nx_, ny_)), max_narrow_level_ + 1) <
               static_cast<double>(NarrowCell::kBoundaryBit)) {
      ++max_narrow_level_;
    }
    narrow_.reserve(static_cast<size_t>(nx_) * ny_);
    for (int y = 0; y < ny_; ++y) {
      for (int x = 0; x < nx_; ++x) {
        const BoxRelation rel =
            periodic_ ? BoxRelation::kInside : domain_.Classify(LevelBox(x, y, base_side_));
        if (rel == BoxRelation::kOutside) continue;
        narrow_.push_back(
            {static_cast<uint32_t>(x),
             static_cast<uint32_t>(y) |
                 (rel == BoxRelation::kCrossesBoundary ? NarrowCell::kBoundaryBit : 0)});
      }
    }
    live_ = narrow_.size();
    return absl::OkStatus();
  }

  // Stores the pinned disks in the grid before any dart. A code rounds the centre to 2^-32 of a
  // cell; the packing gets the exact centre back from pinned_cells_.
  absl::Status AddPinned(std::span<const Point2> pinned) {
    for (size_t i = 0; i < pinned.size(); ++i) {
      const Point2 p = domain_.Wrap(pinned[i]);
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !domain_.Contains(p)) {
        return absl::InvalidArgumentError(
            absl::StrCat("pinned disk ", i, " at (", p.x, ", ", p.y, ") lies outside the domain"));
      }
      const BaseCell b = BaseOf(p);
      const double r = sizing_.Radius(p);
      const bool conflict = AnyNeighbour(b, [&](const Neighbour& nb) {
        const double rr = std::min(r, CellRadius(nb.index)) * (1 - kEps);
        return SquaredDistance(p, nb.center) < rr * rr;
      });
      if (conflict || cell_code_[b.index] != kEmpty) {
        return absl::InvalidArgumentError(absl::StrCat("pinned disk ", i, " at (", p.x, ", ", p.y,
                                                       ") conflicts with an earlier one"));
      }
      AddExactDisk(b, p, /*pinned=*/true);
    }
    return absl::OkStatus();
  }

  Box2 LevelBox(uint64_t x, uint64_t y, double side) const {
    const Point2 lo{origin_.x + x * side, origin_.y + y * side};
    return {lo, {lo.x + side, lo.y + side}};
  }

  BaseCell BaseOf(int x, int y) const {
    return {x, y, static_cast<size_t>(y + halo_) * stride_ + (x + halo_)};
  }
  // The base cell holding p (clamped onto the grid).
  BaseCell BaseOf(Point2 p) const {
    return BaseOf(std::clamp(static_cast<int>((p.x - origin_.x) / base_side_), 0, nx_ - 1),
                  std::clamp(static_cast<int>((p.y - origin_.y) / base_side_), 0, ny_ - 1));
  }
  // The base cell of a level cell.
  template <typename C>
  BaseCell BaseOf(const C& c) const {
    return BaseOf(static_cast<int>(c.x >> level_), static_cast<int>(c.row() >> level_));
  }
  // The centre coded `code` in the (possibly halo) base cell (x, y).
  Point2 Center(uint64_t code, int x, int y) const {
    return {origin_.x + (x + static_cast<double>(code >> 32) * kLattice) * base_side_,
            origin_.y + (y + static_cast<double>(code & 0xffffffffu) * kLattice) * base_side_};
  }
  double CellRadius(size_t i) const { return uniform_ ? r_min_ : cell_radius_[i]; }

  // Calls f(neighbour) for the occupied cells near base cell b, nearest first, until f returns
  // true; returns whether one did.
  template <typename F>
  bool AnyNeighbour(const BaseCell& b, F&& f) const {
    const uint64_t* codes = cell_code_.data();
    for (const Offset& o : offsets_) {
      const size_t i = b.index + o.linear;
      const uint64_t code = codes[i];
      if (code == kEmpty) continue;
      if (f(Neighbour{i, Center(code, b.x + o.dx, b.y + o.dy)})) return true;
    }
    return false;
  }

  // Whether the neighbour's disk covers all of pts (within the tolerance).
  bool CoversAll(const Neighbour& n, const Point2* pts, size_t count) const {
    const double r = CellRadius(n.index);
    const double r2 = r * r * (1 + kEps);
    for (size_t k = 0; k < count; ++k) {
      if (SquaredDistance(pts[k], n.center) > r2) return false;
    }
    return true;
  }

  void Store(int x, int y, uint64_t code, double r) {
    const size_t i = BaseOf(x, y).index;
    cell_code_[i] = code;
    fresh_[i >> 6] |= uint64_t{1} << (i & 63);
    fresh_cells_.push_back(i);
    if (!uniform_) cell_radius_[i] = r;
  }

  void AddDisk(const BaseCell& b, uint64_t code, Point2 c) {
    ++disk_count_;
    const double r = uniform_ ? r_min_ : sizing_.Radius(c);
    if (!periodic_) {
      Store(b.x, b.y, code, r);
      return;
    }
    // Every periodic copy that falls on the padded grid (several on a torus smaller than the
    // halo).
    const int wraps = (halo_ + nx_ - 1) / nx_;
    for (int ky = -wraps; ky <= wraps; ++ky) {
      const int y = b.y + ky * ny_;
      if (y < -halo_ || y >= ny_ + halo_) continue;
      for (int kx = -wraps; kx <= wraps; ++kx) {
        const int x = b.x + kx * nx_;
        if (x < -halo_ || x >= nx_ + halo_) continue;
        Store(x, y, code, r);
      }
    }
  }

  template <typename C>
  void PrefetchNeighbours(const C& cell) const {
    if (cell.dead()) return;
    const uint64_t* row =
        &cell_code_[BaseOf(cell).index - static_cast<size_t>(halo_) * stride_ - halo_];
    // Each row of the neighbourhood may straddle two cache lines: fetch both ends.
    for (int dy = 0; dy <= 2 * halo_; ++dy, row += stride_) {
      for (int dx = 0; dx < 2 * halo_; dx += 8) __builtin_prefetch(row + dx);
      __builtin_prefetch(row + 2 * halo_);
    }
  }

  // Darts uniform over the union of the live cells, all of one size: each accepted centre is
  // uniform over the uncovered part of D (rejection of covered darts keeps it so). Darts go in
  // blocks, in two passes. The first tests each dart against the disks there were when the block
  // began, in parallel (reads only); a dart those disks cover is covered still, as disks are never
  // removed. The second goes through the block in order and tests only the other darts again,
  // against the disks added since: which darts are accepted is exactly as one dart at a time. (A
  // cell may retire on a different covering disk than a one-at-a-time scan would find first; every
  // such disk covers the whole cell.) The packing does not depend on the thread count. Most darts
  // miss, so most of the work is the parallel pass; the cells a dart will read are prefetched a few
  // darts ahead, as at 10^6 disks the grid is larger than the caches.
  //
  // At the final level a covered dart retires its cell too (the cell is within the tolerance of
  // the covering disk), and so does a dart that falls outside D, through ResolveFinalCell: the
  // level runs until no cell is left.
  template <typename C>
  absl::Status ThrowDarts(HugeVector<C>& active) {
    const bool final_level = level_ == kFinalLevel;
    const int64_t budget =
        final_level
            ? std::numeric_limits<int64_t>::max()
            : static_cast<int64_t>(options_.miss_budget_per_cell * static_cast<double>(live_)) + 1;
    constexpr int64_t kMaxBlock = 16384;
    const uint64_t sub_mask = (uint64_t{1} << level_) - 1;
    const int shift = 32 - level_;
    int64_t thrown = 0;
    while (thrown < budget && live_ > 0) {
      if (control_.ShouldStop()) return control_.StopStatus();
      if (++blocks_ % 16 == 0) {
        control_.Report({"sampling", disk_count_,
                         std::min(0.99, static_cast<double>(disk_count_) / estimate_)});
      }
      if (active.size() > 2 * live_ + 1024) Compact(active);
      const size_t n = active.size();
      // No block much past the level's budget: deep levels have few cells.
      const auto size = static_cast<size_t>(std::clamp<int64_t>(budget - thrown, 256, kMaxBlock));
      block_.resize(size);
      for (Dart& d : block_) {
        d.k = static_cast<uint32_t>(random_.Index(n));
        d.bits = random_.Next();
      }
      const size_t parts = size >= 4096 ? static_cast<size_t>(threads_) : 1;
      RunParts(parts, [&](size_t part) {
        TestDarts(active, size * part / parts, size * (part + 1) / parts, sub_mask, shift);
      });
      for (Dart& d : block_) {
        C& cell = active[d.k];
        if (cell.dead()) continue;  // rejected; not a dart over the live cells
        ++thrown;
        if (d.state == kInvalid) {
          if (final_level) {
            ResolveFinalCell(cell);
            Retire(cell);
          }
          continue;
        }
        if (d.state != kFree) {
          if (d.state == kCoveredRetire) Retire(cell);
          continue;
        }
        // No disk of the block's start covers the dart: only those added since may.
        const BaseCell b = BaseOf(cell);
        const Point2 x = Center(d.code, b.x, b.y);
        bool retire = final_level;
        const bool covered = AnyFreshNeighbour(b, [&](const Neighbour& nb) {
          if (!Covers(nb, x)) return false;
          retire = retire || RetiresCell(nb, cell);
          return true;
        });
        if (!covered) AddDisk(b, d.code, x);
        // After a hit the cell's diagonal is at most r_min: the new disk covers all of it.
        if (!covered || retire) Retire(cell);
        if (live_ == 0) break;
      }
      for (const size_t i : fresh_cells_) fresh_[i >> 6] = 0;
      fresh_cells_.clear();
    }
    Compact(active);
    return absl::OkStatus();
  }

  // A final-level cell whose dart fell outside D (or on the seam, or on the lattice point of
  // empty cells): the cell is covered within the tolerance when one point q of cell ∩ D is
  // covered, as its diagonal is below kEps r_min; otherwise q itself is uncovered and becomes a
  // disk (an uncovered point of D, as any accepted dart; the deterministic choice moves it less
  // than kEps r_min). q is a clip vertex at the boundary (in D), the cell's centre inside.
  template <typename C>
  void ResolveFinalCell(const C& cell) {
    const Box2 box = LevelBox(cell.x, cell.row(), side_);
    Point2 q = box.lo + 0.5 * (box.hi - box.lo);
    if (cell.boundary()) {
      std::vector<Point2> clip;
      domain_.AppendClipVertices(box, &clip);
      if (clip.empty()) return;  // box ∩ D is empty
      q = clip.front();
    }
    const BaseCell b = BaseOf(q);
    if (AnyNeighbour(b, [&](const Neighbour& nb) { return Covers(nb, q); })) return;
    AddExactDisk(b, q, /*pinned=*/false);
  }

  // A disk at p in base cell b whose exact position the packing keeps: the grid's code rounds it
  // to 2^-32 of a cell.
  void AddExactDisk(const BaseCell& b, Point2 p, bool pinned) {
    const auto lattice = [](double t) {
      return static_cast<uint64_t>(std::clamp(std::nearbyint(t * 0x1.0p32), 0.0, 4294967295.0));
    };
    const uint64_t ox = lattice((p.x - origin_.x) / base_side_ - b.x);
    uint64_t oy = lattice((p.y - origin_.y) / base_side_ - b.y);
    if (((ox << 32) | oy) == kEmpty) --oy;  // the one lattice point reserved for empty cells
    AddDisk(b, (ox << 32) | oy, p);
    exact_cells_.emplace(b.index, ExactCenter{p, pinned});
  }

  // As AnyNeighbour, over the cells that got their disk during the current block only: a bit map
  // of the padded grid (an eighth of a byte a cell, cache-resident) instead of the grid itself.
  template <typename F>
  bool AnyFreshNeighbour(const BaseCell& b, F&& f) const {
    for (const Offset& o : offsets_) {
      const size_t i = b.index + o.linear;
      if (((fresh_[i >> 6] >> (i & 63)) & 1) == 0) continue;
      if (f(Neighbour{i, Center(cell_code_[i], b.x + o.dx, b.y + o.dy)})) return true;
    }
    return false;
  }

  // The first pass over block_[begin, end): each dart's code and its state against the disks of
  // the grid as it is (see ThrowDarts). Reads only.
  template <typename C>
  void TestDarts(const HugeVector<C>& active, size_t begin, size_t end, uint64_t sub_mask,
                 int shift) {
    constexpr size_t kAheadCell = 16, kAheadRows = 8;
    const bool final_level = level_ == kFinalLevel;
    for (size_t i = begin; i < end; ++i) {
      if (i + kAheadCell < end) __builtin_prefetch(&active[block_[i + kAheadCell].k]);
      if (i + kAheadRows < end) PrefetchNeighbours(active[block_[i + kAheadRows].k]);
      Dart& d = block_[i];
      d.state = kInvalid;
      const C& cell = active[d.k];
      if (cell.dead()) continue;
      const bool boundary = cell.boundary();
      const uint64_t cy = cell.row();
      // The level cell is sub-cell (x & mask, y & mask) of its base cell; the lattice offsets
      // of its points share their top `level` bits with that sub-cell index.
      const BaseCell b = BaseOf(cell);
      const uint64_t ox =
          (static_cast<uint64_t>(cell.x & sub_mask) << shift) | ((d.bits >> 32) >> level_);
      const uint64_t oy =
          (static_cast<uint64_t>(cy & sub_mask) << shift) | ((d.bits & 0xffffffffu) >> level_);
      d.code = (ox << 32) | oy;
      if (d.code == kEmpty) continue;  // the one lattice point that marks empty cells
      const Point2 x = Center(d.code, b.x, b.y);
      if (periodic_ && (x.x >= period_ || x.y >= period_)) continue;  // round-off at the seam
      if (boundary && !domain_.Contains(x)) continue;
      d.state = kFree;
      AnyNeighbour(b, [&](const Neighbour& nb) {
        if (!Covers(nb, x)) return false;
        d.state = final_level || RetiresCell(nb, cell) ? kCoveredRetire : kCovered;
        return true;
      });
    }
  }

  // Whether the neighbour's disk holds x (a miss).
  bool Covers(const Neighbour& nb, Point2 x) const {
    const double r = CellRadius(nb.index);
    return SquaredDistance(x, nb.center) < r * r;
  }
  // After a miss: whether the disk that covers the dart covers the whole (interior) cell, which
  // then retires at once, so that later darts waste less time on it.
  template <typename C>
  bool RetiresCell(const Neighbour& nb, const C& cell) const {
    if (cell.boundary()) return false;
    const Point2 lo{origin_.x + static_cast<double>(cell.x) * side_,
                    origin_.y + static_cast<double>(cell.row()) * side_};
    const Point2 corners[4] = {
        lo, {lo.x + side_, lo.y}, {lo.x, lo.y + side_}, {lo.x + side_, lo.y + side_}};
    return CoversAll(nb, corners, 4);
  }

  template <typename C>
  void Retire(C& cell) {
    cell.x = C::kDead;
    --live_;
  }

  // Drops dead cells, keeping the order (and with it the locality of the refinement pass).
  template <typename C>
  void Compact(HugeVector<C>& active) {
    std::erase_if(active, [](const C& c) { return c.dead(); });
    live_ = active.size();
  }

  // Splits every active cell into four and keeps the children that meet D and are not covered by
  // a single disk. The 3 x 3 lattice points of a parent are tested once against each nearby
  // disk, as bit masks; children at the boundary use the exact clip vertices instead.
  // The children are of type Out: wide cells once the next level's coordinates need them.
  template <typename In, typename Out>
  absl::Status Refine(const HugeVector<In>& active, HugeVector<Out>* out) {
    // Each parent's children depend on the grid alone: ranges of parents are refined on their
    // own threads and joined in order, the same cells as one pass.
    const size_t n = active.size();
    const size_t parts = n >= 65536 ? static_cast<size_t>(threads_) : 1;
    std::vector<HugeVector<Out>> next(parts);
    std::vector<char> done(parts, 0);
    const auto run = [&](size_t part) {
      next[part].reserve(n / parts * 2 + 16);
      std::vector<Neighbour> candidates;
      done[part] =
          RefineRange(active, n * part / parts, n * (part + 1) / parts, &next[part], &candidates);
    };
    RunParts(parts, run);
    for (const char d : done) {
      if (!d) return control_.StopStatus();
    }
    if (parts > 1) {
      size_t total = 0;
      for (const auto& part : next) total += part.size();
      next[0].reserve(total);
      for (size_t part = 1; part < parts; ++part) {
        next[0].insert(next[0].end(), next[part].begin(), next[part].end());
      }
    }
    *out = std::move(next[0]);
    live_ = out->size();
    return absl::OkStatus();
  }

  // Refine's children of active[begin, end) appended to *next; false when told to stop.
  template <typename In, typename Out>
  bool RefineRange(const HugeVector<In>& active, size_t begin, size_t end, HugeVector<Out>* next,
                   std::vector<Neighbour>* candidates) const {
    const double half = side_ / 2;
    const double half_diagonal = side_ * (std::numbers::sqrt2 / 2);
    // Bit (row * 3 + col) is lattice point (col, row); each child needs its four corners.
    static constexpr uint16_t kChildMask[4] = {0b000011011, 0b000110110, 0b011011000, 0b110110000};
    for (size_t n = begin; n < end; ++n) {
      if ((n & 65535) == 0 && control_.ShouldStop()) return false;
      const In c = active[n];
      const bool boundary = c.boundary();
      const uint64_t cy = c.row();
      const Point2 lo{origin_.x + static_cast<double>(c.x) * side_,
                      origin_.y + static_cast<double>(cy) * side_};
      Point2 lattice[9];
      for (int row = 0; row < 3; ++row) {
        for (int col = 0; col < 3; ++col) {
          lattice[row * 3 + col] = {lo.x + col * half, lo.y + row * half};
        }
      }
      const Point2 mid = lattice[4];
      // A disk reaching a lattice point has its centre within r + half diagonal of the middle;
      // one within r - half diagonal covers the whole parent.
      uint16_t covered_children = 0;
      AnyNeighbour(BaseOf(c), [&](const Neighbour& nb) {
        const double r = CellRadius(nb.index);
        const double d2 = SquaredDistance(mid, nb.center);
        if (d2 > (r + half_diagonal) * (r + half_diagonal)) return false;
        if (r > half_diagonal && d2 <= (r - half_diagonal) * (r - half_diagonal)) {
          covered_children = 0b1111;
          return true;
        }
        const double r2 = r * r * (1 + kEps);
        uint16_t inside = 0;
        for (int k = 0; k < 9; ++k) {
          if (SquaredDistance(lattice[k], nb.center) <= r2) inside |= uint16_t{1} << k;
        }
        for (int k = 0; k < 4; ++k) {
          if ((inside & kChildMask[k]) == kChildMask[k]) covered_children |= uint16_t{1} << k;
        }
        return covered_children == 0b1111;
      });
      for (uint32_t k = 0; k < 4; ++k) {
        if (covered_children & (1u << k)) continue;
        using Coord = decltype(Out::x);
        const Coord x = 2 * static_cast<Coord>(c.x) + (k & 1);
        const Coord y = 2 * static_cast<Coord>(cy) + (k >> 1);
        bool child_boundary = false;
        if (boundary) {
          const Box2 b = LevelBox(x, y, half);
          const BoxRelation rel = domain_.Classify(b);
          if (rel == BoxRelation::kOutside) continue;
          child_boundary = rel == BoxRelation::kCrossesBoundary;
          if (child_boundary && ClipCovered(b, candidates)) continue;
        }
        next->push_back({x, y | (child_boundary ? Out::kBoundaryBit : Coord{0})});
      }
    }
    return true;
  }

  // Whether one disk covers box ∩ D (a boundary cell): it must cover every clip vertex. The
  // vertices are streamed and the disks that may cover them all narrowed as they come, so an
  // uncovered cell costs the clip vertices up to the first one none covers: a jagged boundary
  // puts many edges in a cell, and clipping them all made the refinement quadratic (issue 9).
  bool ClipCovered(const Box2& box, std::vector<Neighbour>* candidates) const {
    // A disk covering a point of the box has its centre within r (1 + eps) + half a diagonal of
    // the box's centre, in the box's base cell's neighbourhood.
    const Point2 mid{0.5 * (box.lo.x + box.hi.x), 0.5 * (box.lo.y + box.hi.y)};
    const double half_diagonal = 0.5 * Distance(box.lo, box.hi);
    candidates->clear();
    AnyNeighbour(BaseOf(mid), [&](const Neighbour& nb) {
      const double reach = CellRadius(nb.index) * (1 + kEps) + half_diagonal;
      if (SquaredDistance(mid, nb.center) <= reach * reach) candidates->push_back(nb);
      return false;
    });
    bool any = false;
    domain_.ForEachClipVertex(box, [&](Point2 v) {
      any = true;
      // As CoversAll, one point at a time.
      std::erase_if(*candidates, [&](const Neighbour& nb) {
        const double r = CellRadius(nb.index);
        return SquaredDistance(v, nb.center) > r * r * (1 + kEps);
      });
      return !candidates->empty();
    });
    return !any || !candidates->empty();  // no vertex: box ∩ D is empty or degenerate
  }

  const Domain& domain_;
  const SizingFunction& sizing_;
  const RunControl& control_;
  const MpsOptions options_;
  Xoshiro256PlusPlus random_;
  const bool periodic_;
  const bool uniform_;
  const double r_min_, r_max_;
  double estimate_ = 1;
  int64_t disk_count_ = 0;
  int64_t blocks_ = 0;

  Point2 origin_;
  double base_side_ = 0;  // level-0 cell side, <= r_min / sqrt(2): one centre a cell at most
  double side_ = 0;       // the current level's cell side
  double period_ = 0;
  int nx_ = 0, ny_ = 0, halo_ = 0, stride_ = 0, level_ = 0;
  int max_narrow_level_ = 0;        // the deepest level of narrow cells; wide cells below it
  HugeVector<uint64_t> cell_code_;  // padded base grid; kEmpty where no centre
  HugeVector<double> cell_radius_;  // padded base grid, variable radii only
  std::vector<Offset> offsets_;     // neighbour cells, nearest first
  // A dart of the current block: its cell (index into the active cells), random bits, code and
  // state against the disks there were when the block began.
  enum DartState : uint8_t { kInvalid, kFree, kCovered, kCoveredRetire };
  struct Dart {
    uint32_t k;
    DartState state;
    uint64_t bits;
    uint64_t code;
  };
  std::vector<Dart> block_;
  // The padded-grid cells stored since the current block began, as bits and as a list (to clear).
  std::vector<uint64_t> fresh_;
  std::vector<size_t> fresh_cells_;
  int threads_ = 1;
  // The active cells of the current level: narrow ones down to max_narrow_level_, then wide.
  HugeVector<NarrowCell> narrow_;
  HugeVector<WideCell> wide_;
  size_t live_ = 0;
  // Padded-grid cell -> exact centre of a disk whose grid code rounds it: the pinned disks and
  // those of ResolveFinalCell (empty in most packings).
  struct ExactCenter {
    Point2 center;
    bool pinned;
  };
  std::unordered_map<size_t, ExactCenter> exact_cells_;
};

}  // namespace

double EstimateMpsDiskCount(const Domain& domain, const SizingFunction& bound_sizing) {
  // N pi r^2 / 4 = rho area, integrated over a variable r.
  return kMpsDensity * 4 / std::numbers::pi * bound_sizing.InverseSquareIntegral(domain);
}

double EstimateMpsGridCells(const Domain& domain, const SizingFunction& bound_sizing) {
  const double side = bound_sizing.min_radius() / std::numbers::sqrt2;
  const Box2& box = domain.bounding_box();
  return std::max(1.0, std::ceil(box.width() / side)) *
         std::max(1.0, std::ceil(box.height() / side));
}

double EstimateMpsBoundaryWork(const Domain& domain, const SizingFunction& bound_sizing) {
  const double side = bound_sizing.min_radius() / std::numbers::sqrt2;
  double work = 0;
  for (const Segment2& e : domain.boundary()) {
    work += 1 + (std::abs(e.b.x - e.a.x) + std::abs(e.b.y - e.a.y)) / side;
  }
  return work;
}

absl::StatusOr<Packing> SampleMaximalPoissonDisks(const Domain& domain,
                                                  const SizingFunction& bound_sizing, uint64_t seed,
                                                  const RunControl& control,
                                                  const MpsOptions& options) {
  return SampleMaximalPoissonDisks(domain, bound_sizing, std::span<const Point2>(), seed, control,
                                   options);
}

absl::StatusOr<Packing> SampleMaximalPoissonDisks(const Domain& domain,
                                                  const SizingFunction& bound_sizing,
                                                  std::span<const Point2> pinned, uint64_t seed,
                                                  const RunControl& control,
                                                  const MpsOptions& options) {
  if (!(bound_sizing.min_radius() > 0) ||
      !(bound_sizing.max_radius() >= bound_sizing.min_radius())) {
    return absl::FailedPreconditionError("the sizing function is not bound to the domain");
  }
  try {
    Sampler sampler(domain, bound_sizing, seed, control, options);
    return sampler.Run(pinned);
  } catch (const std::bad_alloc&) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "out of memory while sampling about ", EstimateMpsDiskCount(domain, bound_sizing),
        " disks; use a larger radius or a smaller domain"));
  }
}

}  // namespace disktune

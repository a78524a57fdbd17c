#include "server/engine/tuning/tiled_phase_runner.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <thread>
#include <utility>

#include "absl/strings/str_cat.h"
#include "server/engine/base/random.h"
#include "server/engine/base/run_parts.h"
#include "server/engine/phases/tuning_random.h"

namespace disktune {
namespace {

inline bool LexLess(Point2 a, Point2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); }

}  // namespace

// A thread's private copy of one tile's neighbourhood and the phases bound to it. The copy keeps
// its grid between tiles, so refilling it allocates nothing.
struct TiledPhaseRunner::Worker {
  explicit Worker(const Packing& packing) : local(packing.domain(), packing.sizing()) {}
  Packing local;
  std::array<std::unique_ptr<PhaseOperation>, 6> operations;
  // The copy's disks at the start, by local index: global ids and centres.
  std::vector<int32_t> global_ids;
  std::vector<Point2> start_centers;
  std::vector<std::pair<Point2, int32_t>> unmatched_before;  // centre, global id
  std::vector<Point2> unmatched_after;
};

// A tile's changes as global edits, and its counts.
struct TiledPhaseRunner::TileResult {
  std::vector<int32_t> removed;  // global ids of disks gone or moved
  std::vector<Point2> added;     // centres new or moved to
  TileGroupOutcome outcome;
};

absl::StatusOr<TiledPhaseRunner> TiledPhaseRunner::Create(const Packing& packing,
                                                          const TiledRunOptions& options) {
  const double min_side = 2 * (kLocalReadReach + kLocalWriteReach);
  if (!(options.min_tile_side >= min_side)) {
    return absl::InvalidArgumentError(
        absl::StrCat("min_tile_side must be >= ", min_side, " r_max, got ", options.min_tile_side));
  }
  if (options.threads < 0) return absl::InvalidArgumentError("threads must be >= 0");
  const double r = packing.max_radius();
  const Box2 box = packing.domain().bounding_box();
  const double wanted = options.min_tile_side * r;
  double side = 0;
  int columns = 0, rows = 0;
  if (packing.domain().periodic()) {
    // Tiles divide the torus, an even number across, so that the parity groups close round it.
    int k = static_cast<int>(std::floor(box.width() / wanted));
    k -= k % 2;
    if (k < 4) {
      return absl::FailedPreconditionError(absl::StrCat("the torus is ", box.width() / r,
                                                        " r_max across; tiling needs ",
                                                        4 * options.min_tile_side));
    }
    side = box.width() / k;
    columns = rows = k;
  } else {
    if (box.width() < 4 * wanted || box.height() < 4 * wanted) {
      return absl::FailedPreconditionError(
          absl::StrCat("the domain is ", std::min(box.width(), box.height()) / r,
                       " r_max across; tiling needs ", 4 * options.min_tile_side));
    }
    side = wanted;
    // One more column and row than needed: the tiling starts up to a tile before the box.
    columns = static_cast<int>(std::ceil(box.width() / side)) + 1;
    rows = static_cast<int>(std::ceil(box.height() / side)) + 1;
  }
  int threads = options.threads;
  if (threads == 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<std::unique_ptr<Worker>> workers;
  for (int t = 0; t < threads; ++t) workers.push_back(std::make_unique<Worker>(packing));
  return TiledPhaseRunner(threads, side, columns, rows, r, std::move(workers));
}

TiledPhaseRunner::TiledPhaseRunner(int threads, double tile_side, int columns, int rows,
                                   double max_radius, std::vector<std::unique_ptr<Worker>> workers)
    : threads_(threads),
      tile_side_(tile_side),
      columns_(columns),
      rows_(rows),
      max_radius_(max_radius),
      workers_(std::move(workers)) {}
TiledPhaseRunner::TiledPhaseRunner(TiledPhaseRunner&&) noexcept = default;
TiledPhaseRunner& TiledPhaseRunner::operator=(TiledPhaseRunner&&) noexcept = default;
TiledPhaseRunner::~TiledPhaseRunner() = default;

void TiledPhaseRunner::RunTile(Worker& worker, const Packing& packing, TuningPhase phase,
                               Point2 center, double attempts_per_disk, uint64_t seed,
                               const RunControl& control, TileResult* out) const {
  out->removed.clear();
  out->added.clear();
  out->outcome = {};
  Packing& local = worker.local;
  const Domain& domain = packing.domain();
  const double half = tile_side_ / 2;
  const double copy_half = half + (kLocalReadReach + 1) * max_radius_;
  // Half-open, so that each disk belongs to one tile.
  const auto in_tile = [&](Point2 x) {
    const Vector2 d = domain.Displacement(center, x);
    return d.x >= -half && d.x < half && d.y >= -half && d.y < half;
  };

  local.Clear();
  worker.global_ids.clear();
  worker.start_centers.clear();
  int64_t tile_disks = 0;
  packing.ForEachInSquare(center, copy_half, [&](int32_t j, Vector2 d) {
    const Point2 c = packing.center(j);
    if (packing.pinned(j)) {
      local.AddPinned(c);
    } else {
      local.Add(c);
    }
    worker.global_ids.push_back(j);
    worker.start_centers.push_back(c);
    tile_disks += d.x >= -half && d.x < half && d.y >= -half && d.y < half;
  });
  const auto attempts = static_cast<int64_t>(std::llround(attempts_per_disk * tile_disks));
  if (attempts == 0) return;

  auto& operation = worker.operations[static_cast<size_t>(phase)];
  if (operation == nullptr) {
    auto made = MakePhaseOperation(phase, local);
    if (!made.ok()) return;  // the phase does not suit the packing: no attempts
    operation = *std::move(made);
  }
  if (!operation->local()) return;  // crystal growth: no tiled attempts
  TuningRng rng(seed);
  const double density = packing.density();
  TileGroupOutcome& outcome = out->outcome;
  for (int64_t k = 0; k < attempts; ++k) {
    if ((k & 31) == 31 && control.ShouldStop()) {
      outcome.stopped = true;
      break;
    }
    // A disk of the tile, chosen as the phase's Attempt would choose it: the copy also holds the
    // neighbourhood around the tile.
    int32_t p = -1;
    for (int draw = 0; draw < 4096 && p < 0 && !local.empty(); ++draw) {
      const auto i = static_cast<int32_t>(UniformIndex(rng, static_cast<uint64_t>(local.size())));
      if (!in_tile(local.center(i))) continue;
      const double w = operation->SelectionWeight(local, i, density);
      if (w >= 1 || UniformUnit(rng) < w) p = i;
    }
    if (p < 0) break;  // the tile has lost its disks
    outcome += operation->AttemptAt(local, p, rng);
  }

  // The edits. Most disks keep their place and their local index; the others (changed, or given
  // another index by a swap-remove) are matched by position, so that only the changed ones remain.
  const auto start_count = static_cast<int32_t>(worker.start_centers.size());
  auto& before = worker.unmatched_before;
  auto& after = worker.unmatched_after;
  before.clear();
  after.clear();
  for (int32_t i = 0; i < std::max<int32_t>(start_count, static_cast<int32_t>(local.size())); ++i) {
    const bool had = i < start_count, has = i < local.size();
    if (had && has && local.center(i) == worker.start_centers[i]) continue;
    if (had) before.emplace_back(worker.start_centers[i], worker.global_ids[i]);
    if (has) after.push_back(local.center(i));
  }
  std::sort(before.begin(), before.end(),
            [](const auto& a, const auto& b) { return LexLess(a.first, b.first); });
  std::sort(after.begin(), after.end(), [](Point2 a, Point2 b) { return LexLess(a, b); });
  size_t i = 0, j = 0;
  while (i < before.size() || j < after.size()) {
    if (j == after.size() || (i < before.size() && LexLess(before[i].first, after[j]))) {
      out->removed.push_back(before[i++].second);
    } else if (i == before.size() || LexLess(after[j], before[i].first)) {
      out->added.push_back(after[j++]);
    } else {
      ++i, ++j;
    }
  }
}

TileGroupOutcome TiledPhaseRunner::RunGroup(Packing& packing, TuningPhase phase, int group,
                                            Point2 origin, double attempts_per_disk, uint64_t seed,
                                            const RunControl& control) {
  const TileGroupOutcome total =
      ComputeGroup(packing, phase, group, origin, attempts_per_disk, seed, control);
  ApplyGroup(packing);
  return total;
}

TileGroupOutcome TiledPhaseRunner::ComputeGroup(const Packing& packing, TuningPhase phase,
                                                int group, Point2 origin, double attempts_per_disk,
                                                uint64_t seed, const RunControl& control) {
  TileGroupOutcome total;
  pending_.clear();
  if (packing.empty() || group < 0 || group > 3 || !(attempts_per_disk > 0)) return total;
  const Domain& domain = packing.domain();
  const Box2 box = domain.bounding_box();
  // The tiling's first corner: on the torus anywhere (modulo the side), in a polygon's box up to
  // one tile before its low corner.
  const double ox = std::fmod(std::fmod(origin.x - box.lo.x, tile_side_) + tile_side_, tile_side_);
  const double oy = std::fmod(std::fmod(origin.y - box.lo.y, tile_side_) + tile_side_, tile_side_);
  const double x0 = domain.periodic() ? box.lo.x + ox : box.lo.x - ox;
  const double y0 = domain.periodic() ? box.lo.y + oy : box.lo.y - oy;
  std::vector<Point2> centers;
  std::vector<uint64_t> tile_ids;
  for (int row = group / 2; row < rows_; row += 2) {
    for (int column = group % 2; column < columns_; column += 2) {
      centers.push_back({x0 + (column + 0.5) * tile_side_, y0 + (row + 0.5) * tile_side_});
      tile_ids.push_back(static_cast<uint64_t>(row) * columns_ + column);
    }
  }
  std::vector<TileResult> results(centers.size());
  std::atomic<size_t> next{0};
  const auto work = [&](Worker& worker) {
    for (size_t t = next.fetch_add(1); t < centers.size(); t = next.fetch_add(1)) {
      // Told to stop: the tiles not started yet are left as they are.
      if (control.ShouldStop()) {
        results[t].outcome.stopped = true;
        continue;
      }
      RunTile(worker, packing, phase, domain.Wrap(centers[t]), attempts_per_disk,
              DeriveSeed(seed, tile_ids[t]), control, &results[t]);
    }
  };
  // A worker's exception (say std::bad_alloc in its copy) reaches the caller; the packing itself
  // is only read here.
  RunParts(std::max<size_t>(1, std::min(workers_.size(), centers.size())),
           [&](size_t w) { work(*workers_[w]); });

  for (const TileResult& r : results) {
    total += static_cast<const ChangeCounts&>(r.outcome);
    total.stopped = total.stopped || r.outcome.stopped;
  }
  pending_ = std::move(results);
  return total;
}

void TiledPhaseRunner::ApplyGroup(Packing& packing) {
  // Written back in tile order: moves first (a removed disk paired with an added centre keeps its
  // index), then removals from the highest index down (so that the swap-remove never moves a disk
  // still to be removed), then additions.
  std::vector<int32_t> removals;
  for (const TileResult& r : pending_) {
    const size_t moves = std::min(r.removed.size(), r.added.size());
    for (size_t k = 0; k < moves; ++k) packing.Move(r.removed[k], r.added[k]);
    removals.insert(removals.end(), r.removed.begin() + static_cast<ptrdiff_t>(moves),
                    r.removed.end());
  }
  std::sort(removals.begin(), removals.end(), std::greater<>());
  for (const int32_t id : removals) packing.Remove(id);
  for (const TileResult& r : pending_) {
    const size_t moves = std::min(r.removed.size(), r.added.size());
    for (size_t k = moves; k < r.added.size(); ++k) packing.Add(r.added[k]);
  }
  pending_.clear();
}

}  // namespace disktune

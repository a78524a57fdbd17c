// A bucket grid over the domain's bounding box: every cell keeps a singly linked list of the
// disk ids whose centres lie in it, so that neighbour queries within a fixed multiple of the
// largest radius touch O(1) cells, and insertion, removal and relocation are O(1) as well.
// Memory: 4 bytes a disk plus 4 bytes a cell.
#ifndef DISKTUNE_SERVER_ENGINE_GEOMETRY_BACKGROUND_GRID_H_
#define DISKTUNE_SERVER_ENGINE_GEOMETRY_BACKGROUND_GRID_H_

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "server/engine/geometry/geometry.h"

namespace disktune {

class BackgroundGrid {
 public:
  BackgroundGrid() = default;
  // Cells of side >= min_cell_side tiling `extent`; at most about max_cells of them (the cells grow
  // to respect it). Periodic grids wrap around in both directions.
  BackgroundGrid(const Box2& extent, double min_cell_side, bool periodic, int64_t max_cells);

  int columns() const { return nx_; }
  int rows() const { return ny_; }
  double cell_width() const { return cw_; }
  double cell_height() const { return ch_; }
  int CellOf(Point2 p) const;

  // Ids are dense indices 0..n-1, managed by the caller.
  void Insert(int32_t id, Point2 p);
  void Erase(int32_t id, Point2 p);
  void Reserve(size_t ids) { next_.reserve(ids); }
  // Empties the cell holding p (Clear of a packing: one call per disk, not per cell).
  void ClearCellOf(Point2 p) { head_[CellOf(p)] = -1; }

  // Calls f(id) for every id in the cells that meet the square of half-side `reach` around p
  // (each id once, also when the square wraps around a small torus). The caller filters by
  // exact distance.
  template <typename F>
  void ForEachCandidate(Point2 p, double reach, F&& f) const {
    const double fx = (p.x - extent_.lo.x) / cw_;
    const double fy = (p.y - extent_.lo.y) / ch_;
    int x0 = static_cast<int>(std::floor(fx - reach / cw_));
    int x1 = static_cast<int>(std::floor(fx + reach / cw_));
    int y0 = static_cast<int>(std::floor(fy - reach / ch_));
    int y1 = static_cast<int>(std::floor(fy + reach / ch_));
    if (periodic_) {
      if (x1 - x0 + 1 >= nx_) x0 = 0, x1 = nx_ - 1;
      if (y1 - y0 + 1 >= ny_) y0 = 0, y1 = ny_ - 1;
    } else {
      // Clamped at both ends, as CellOf clamps: a point on the extent's upper side (a polygon
      // vertex at the bounding box's right or top) is stored in the last cell, where its own
      // coordinate floors to one past it, and a query of reach 0 there must still look.
      x0 = std::clamp(x0, 0, nx_ - 1), y0 = std::clamp(y0, 0, ny_ - 1);
      x1 = std::clamp(x1, 0, nx_ - 1), y1 = std::clamp(y1, 0, ny_ - 1);
    }
    for (int y = y0; y <= y1; ++y) {
      const int wy = periodic_ ? Wrap(y, ny_) : y;
      for (int x = x0; x <= x1; ++x) {
        const int wx = periodic_ ? Wrap(x, nx_) : x;
        for (int32_t id = head_[static_cast<size_t>(wy) * nx_ + wx]; id >= 0; id = next_[id]) {
          f(id);
        }
      }
    }
  }

  size_t MemoryBytes() const { return head_.capacity() * 4 + next_.capacity() * 4; }

 private:
  static int Wrap(int i, int n) { return i < 0 ? i + n : (i >= n ? i - n : i); }

  Box2 extent_;
  bool periodic_ = false;
  int nx_ = 1, ny_ = 1;
  double cw_ = 1, ch_ = 1;
  std::vector<int32_t> head_{-1};  // first id of each cell, -1 if none
  std::vector<int32_t> next_;      // next id in the same cell, -1 at the end
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_GEOMETRY_BACKGROUND_GRID_H_

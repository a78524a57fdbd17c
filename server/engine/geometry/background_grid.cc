#include "server/engine/geometry/background_grid.h"

#include <algorithm>
#include <cmath>

namespace disktune {

BackgroundGrid::BackgroundGrid(const Box2& extent, double min_cell_side, bool periodic,
                               int64_t max_cells)
    : extent_(extent), periodic_(periodic) {
  const double w = std::max(extent.width(), kTinyLength);
  const double h = std::max(extent.height(), kTinyLength);
  double side = std::max(min_cell_side, kTinyLength);
  // Grow the cells until the grid fits its budget.
  while ((w / side) * (h / side) > static_cast<double>(std::max<int64_t>(max_cells, 1))) {
    side *= 1.25;
  }
  // On the torus the cells must tile the square exactly: round the count down.
  nx_ = std::max(1, static_cast<int>(std::floor(w / side)));
  ny_ = std::max(1, static_cast<int>(std::floor(h / side)));
  cw_ = w / nx_;
  ch_ = h / ny_;
  head_.assign(static_cast<size_t>(nx_) * ny_, -1);
}

int BackgroundGrid::CellOf(Point2 p) const {
  const int x = std::clamp(static_cast<int>((p.x - extent_.lo.x) / cw_), 0, nx_ - 1);
  const int y = std::clamp(static_cast<int>((p.y - extent_.lo.y) / ch_), 0, ny_ - 1);
  return y * nx_ + x;
}

void BackgroundGrid::Insert(int32_t id, Point2 p) {
  if (static_cast<size_t>(id) >= next_.size()) next_.resize(static_cast<size_t>(id) + 1, -1);
  int32_t& head = head_[CellOf(p)];
  next_[id] = head;
  head = id;
}

void BackgroundGrid::Erase(int32_t id, Point2 p) {
  int32_t* link = &head_[CellOf(p)];
  while (*link >= 0 && *link != id) link = &next_[*link];
  if (*link == id) *link = next_[id];
  next_[id] = -1;
}

}  // namespace disktune

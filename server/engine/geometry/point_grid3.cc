#include "server/engine/geometry/point_grid3.h"

namespace disktune {

void PointGrid3::Insert(int32_t id, Point3 p) {
  if (next_.size() <= static_cast<size_t>(id)) next_.resize(static_cast<size_t>(id) + 1, -1);
  auto [it, inserted] = heads_.try_emplace(GridCell3Of(p, inverse_side_), id);
  next_[static_cast<size_t>(id)] = inserted ? -1 : it->second;
  it->second = id;
}

}  // namespace disktune

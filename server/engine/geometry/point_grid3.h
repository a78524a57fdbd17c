// A hashed uniform grid of 3D points: only the cells that hold a point take memory, so a surface
// (a 2D set in a 3D box) costs what its points cost, not what its bounding box does. The surface
// sampler and the surface verifier share it for their neighbour searches; the surface tuners' grid
// of removable ids (surface_tuning.cc) shares its cells.
#ifndef DISKTUNE_SERVER_ENGINE_GEOMETRY_POINT_GRID3_H_
#define DISKTUNE_SERVER_ENGINE_GEOMETRY_POINT_GRID3_H_

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "server/engine/geometry/geometry3.h"

namespace disktune {

// A cell of a hashed uniform 3D grid: the floors of a point's coordinates over the cell side.
struct GridCell3 {
  int64_t i = 0, j = 0, k = 0;
  friend bool operator==(const GridCell3&, const GridCell3&) = default;
  template <typename H>
  friend H AbslHashValue(H h, const GridCell3& c) {
    return H::combine(std::move(h), c.i, c.j, c.k);
  }
};

// The cell of p in a grid of cells of side 1 / inverse_side. Each index is clamped to +-2^62
// before the cast (a point 1e30 away at a cell side of 1 would overflow int64): monotone, so a
// query still visits a superset of the points near it.
inline GridCell3 GridCell3Of(Point3 p, double inverse_side) {
  const auto index = [](double t) {
    constexpr double kLimit = 0x1.0p62;
    return static_cast<int64_t>(std::clamp(std::floor(t), -kLimit, kLimit));
  };
  return {index(p.x * inverse_side), index(p.y * inverse_side), index(p.z * inverse_side)};
}

// visit(cell) for every cell from lo to hi (a box of cells), in i, j, k order.
template <typename Visit>
void ForEachGridCell3(GridCell3 lo, GridCell3 hi, Visit&& visit) {
  for (int64_t i = lo.i; i <= hi.i; ++i) {
    for (int64_t j = lo.j; j <= hi.j; ++j) {
      for (int64_t k = lo.k; k <= hi.k; ++k) visit(GridCell3{i, j, k});
    }
  }
}

// The cells meeting the cube [p - radius, p + radius], as ForEachGridCell3 visits them.
template <typename Visit>
void ForEachGridCell3Near(Point3 p, double radius, double inverse_side, Visit&& visit) {
  ForEachGridCell3(GridCell3Of({p.x - radius, p.y - radius, p.z - radius}, inverse_side),
                   GridCell3Of({p.x + radius, p.y + radius, p.z + radius}, inverse_side),
                   std::forward<Visit>(visit));
}

class PointGrid3 {
 public:
  // cell_side > 0 and finite.
  explicit PointGrid3(double cell_side) : side_(cell_side), inverse_side_(1.0 / cell_side) {}

  double cell_side() const { return side_; }
  // Ids are dense indices 0..n-1, managed by the caller (who keeps the points).
  void Insert(int32_t id, Point3 p);

  // Calls visit(id) for every id whose point's cell meets the cube [p - radius, p + radius]: a
  // superset of the points within `radius` of p, which the caller filters by distance.
  template <typename Visit>
  void ForEachNear(Point3 p, double radius, Visit&& visit) const {
    ForEachGridCell3Near(p, radius, inverse_side_, [&](const GridCell3& cell) {
      const auto it = heads_.find(cell);
      if (it == heads_.end()) return;
      for (int32_t id = it->second; id >= 0; id = next_[static_cast<size_t>(id)]) visit(id);
    });
  }

 private:
  double side_;
  double inverse_side_;
  absl::flat_hash_map<GridCell3, int32_t> heads_;  // the first id of each non-empty cell
  std::vector<int32_t> next_;                      // the next id in the same cell, or -1
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_GEOMETRY_POINT_GRID3_H_

// A hashed uniform grid of 3D points: only the cells that hold a point take memory, so a surface
// (a 2D set in a 3D box) costs what its points cost, not what its bounding box does. The surface
// sampler and the surface verifier share it for their neighbour searches.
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
    const Cell lo = CellOf({p.x - radius, p.y - radius, p.z - radius});
    const Cell hi = CellOf({p.x + radius, p.y + radius, p.z + radius});
    for (int64_t i = lo.i; i <= hi.i; ++i) {
      for (int64_t j = lo.j; j <= hi.j; ++j) {
        for (int64_t k = lo.k; k <= hi.k; ++k) {
          const auto it = heads_.find(Cell{i, j, k});
          if (it == heads_.end()) continue;
          for (int32_t id = it->second; id >= 0; id = next_[static_cast<size_t>(id)]) visit(id);
        }
      }
    }
  }

 private:
  struct Cell {
    int64_t i = 0;
    int64_t j = 0;
    int64_t k = 0;
    friend bool operator==(const Cell&, const Cell&) = default;
    template <typename H>
    friend H AbslHashValue(H h, const Cell& c) {
      return H::combine(std::move(h), c.i, c.j, c.k);
    }
  };
  // Clamped to +-2^62 before the cast (a point 1e30 away at a cell side of 1 would overflow
  // int64): monotone, so a query still visits a superset of the points near it.
  static int64_t Index(double t) {
    constexpr double kLimit = 0x1.0p62;
    return static_cast<int64_t>(std::clamp(std::floor(t), -kLimit, kLimit));
  }
  Cell CellOf(Point3 p) const {
    return {Index(p.x * inverse_side_), Index(p.y * inverse_side_), Index(p.z * inverse_side_)};
  }

  double side_;
  double inverse_side_;
  absl::flat_hash_map<Cell, int32_t> heads_;  // the first id of each non-empty cell
  std::vector<int32_t> next_;                 // the next id in the same cell, or -1
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_GEOMETRY_POINT_GRID3_H_

// The figures every packing state reports (guide section 2).
#ifndef DISKTUNE_SERVER_ENGINE_PACKING_PACKING_STATS_H_
#define DISKTUNE_SERVER_ENGINE_PACKING_PACKING_STATS_H_

#include <cstdint>
#include <limits>

#include "server/engine/geometry/geometry.h"

namespace disktune {

struct PackingStats {
  int64_t disk_count = 0;
  double density = 0;
  bool conflict_free = false;
  bool maximal = false;
  // min over pairs of |p_i - p_j| / min(r_i, r_j); +inf with fewer than two disks.
  double min_distance_ratio = std::numeric_limits<double>::infinity();
  // max over x in D of min_i |x - p_i| / r_i.
  double max_gap_ratio = 0;
  // Diagnostics: how many conflicting pairs, and where the largest gap is.
  int64_t conflict_count = 0;
  Point2 max_gap_point;
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_PACKING_PACKING_STATS_H_

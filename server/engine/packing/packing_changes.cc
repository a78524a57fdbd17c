#include "server/engine/packing/packing_changes.h"

#include <bit>
#include <utility>

#include "server/engine/packing/packing.h"

namespace disktune {
namespace {

bool SameDisk(const DiskSlot& a, Point2 center, bool pinned) {
  // Bitwise: a disk moved away and back is unchanged.
  return std::bit_cast<uint64_t>(a.center.x) == std::bit_cast<uint64_t>(center.x) &&
         std::bit_cast<uint64_t>(a.center.y) == std::bit_cast<uint64_t>(center.y) &&
         a.pinned == pinned;
}

}  // namespace

PackingChanges Inverse(const PackingChanges& changes) {
  PackingChanges inverse;
  inverse.base_size = changes.size;
  inverse.size = changes.base_size;
  inverse.radius_square_sum = changes.base_radius_square_sum;
  inverse.base_radius_square_sum = changes.radius_square_sum;
  inverse.after = changes.before;
  inverse.before = changes.after;
  return inverse;
}

void PackingChangeTracker::Start(int64_t size, double radius_square_sum) {
  *this = PackingChangeTracker();
  on_ = true;
  base_size_ = size;
  base_radius_square_sum_ = radius_square_sum;
}

PackingChanges PackingChangeTracker::Take(const Packing& packing) {
  PackingChanges changes;
  changes.base_size = base_size_;
  changes.size = packing.size();
  changes.radius_square_sum = packing.radius_square_sum();
  changes.base_radius_square_sum = base_radius_square_sum_;
  for (const DiskSlot& old : touched_) {
    const int32_t i = old.index;
    touched_bits_[static_cast<size_t>(i) >> 6] &= ~(uint64_t{1} << (i & 63));
    const bool had = i < changes.base_size;
    const bool has = i < changes.size;
    if (had && has) {
      if (SameDisk(old, packing.center(i), packing.pinned(i))) continue;
      changes.after.push_back({i, packing.center(i), packing.pinned(i)});
      changes.before.push_back(old);
    } else if (had) {
      changes.before.push_back(old);
    } else if (has) {
      changes.after.push_back({i, packing.center(i), packing.pinned(i)});
    }
  }
  touched_.clear();
  base_size_ = changes.size;
  base_radius_square_sum_ = changes.radius_square_sum;
  return changes;
}

}  // namespace disktune

// What changed in a packing between two moments, slot by slot (a slot is a disk index): the
// change log a durable store keeps for each revision instead of a copy of the whole packing.
// Disks injected fill slots past the old size, disks ejected leave slots past the new size (a
// removal moves the last disk into the freed slot), disks moved change a slot's centre.
#ifndef DISKTUNE_SERVER_ENGINE_PACKING_PACKING_CHANGES_H_
#define DISKTUNE_SERVER_ENGINE_PACKING_PACKING_CHANGES_H_

#include <cstdint>
#include <vector>

#include "server/engine/geometry/geometry.h"

namespace disktune {

class Packing;

// One slot's disk: its radius follows from the centre (the sizing function).
struct DiskSlot {
  int32_t index = 0;
  Point2 center;
  bool pinned = false;
};

struct PackingChanges {
  int64_t base_size = 0;  // disks before
  int64_t size = 0;       // disks after
  // The packing's running sum of r^2 after the changes (its density for variable radii), kept so
  // that a packing rebuilt from changes reports the same density to the last bit.
  double radius_square_sum = 0;
  // The slots below `size` whose disk differs from before (every slot from base_size up).
  std::vector<DiskSlot> after;
  // The old disks of the slots below `base_size` that changed or were vacated; what undoes the
  // changes. Not needed to replay them.
  std::vector<DiskSlot> before;
  double base_radius_square_sum = 0;

  bool empty() const { return after.empty() && before.empty() && base_size == size; }
};

// The changes that undo `changes`.
PackingChanges Inverse(const PackingChanges& changes);

// Notes which slots of a packing change while it is on, and the old disk of each slot at its first
// change, so that a slice's changes cost O(changes) to collect. Packing owns one; a copy of a
// packing does not track (its tracker starts off).
class PackingChangeTracker {
 public:
  PackingChangeTracker() = default;
  PackingChangeTracker(const PackingChangeTracker&) {}
  PackingChangeTracker& operator=(const PackingChangeTracker&) {
    *this = PackingChangeTracker();
    return *this;
  }
  PackingChangeTracker(PackingChangeTracker&&) noexcept = default;
  PackingChangeTracker& operator=(PackingChangeTracker&&) noexcept = default;

  bool on() const { return on_; }
  // Starts (anew) from a packing of `size` disks whose r^2 sum is `radius_square_sum`.
  void Start(int64_t size, double radius_square_sum);
  void Stop() { *this = PackingChangeTracker(); }

  // Called before slot i changes (or vanishes), with its disk then (ignored for slots at or past
  // the base size, which held nothing before).
  void Touch(int32_t i, Point2 center, bool pinned) {
    const size_t word = static_cast<size_t>(i) >> 6;
    const uint64_t bit = uint64_t{1} << (i & 63);
    if (word >= touched_bits_.size()) touched_bits_.resize(word + 1 + word / 2, 0);
    if ((touched_bits_[word] & bit) != 0) return;
    touched_bits_[word] |= bit;
    touched_.push_back({i, center, pinned});
  }

  // The changes since Start or the last Take, `packing` being the one tracked; starts anew from
  // there.
  PackingChanges Take(const Packing& packing);

  size_t MemoryBytes() const {
    return touched_bits_.capacity() * sizeof(uint64_t) + touched_.capacity() * sizeof(DiskSlot);
  }

 private:
  bool on_ = false;
  int64_t base_size_ = 0;
  double base_radius_square_sum_ = 0;
  std::vector<uint64_t> touched_bits_;
  std::vector<DiskSlot> touched_;  // first-touch order, with the disk before
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_PACKING_PACKING_CHANGES_H_

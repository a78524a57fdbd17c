// The counters that travel together from a phase's attempt to a tile group, the tuner's progress
// and the API: attempts made, attempts that changed the packing, and the changes (the unit of the
// tuning speed figures): disks injected, ejected or moved. One type, summed with +=.
#ifndef DISKTUNE_SERVER_ENGINE_PHASES_CHANGE_COUNTS_H_
#define DISKTUNE_SERVER_ENGINE_PHASES_CHANGE_COUNTS_H_

#include <cstdint>

namespace disktune {

// What one attempt of a tuning phase did to the packing. An attempt that changes nothing leaves
// the packing exactly as it was.
struct PhaseAttempt {
  bool applied = false;  // the packing changed
  int32_t injected = 0;  // net disks added
  int32_t ejected = 0;   // net disks removed
  int32_t moved = 0;     // disks that took a new position (a replaced disk counts as moved)
  int32_t changes() const { return injected + ejected + moved; }
};

// The sums over many attempts.
struct ChangeCounts {
  int64_t attempts = 0;  // phase attempts made
  int64_t applied = 0;   // attempts that changed the packing
  int64_t injected = 0, ejected = 0, moved = 0;

  int64_t changes() const { return injected + ejected + moved; }
  ChangeCounts& operator+=(const ChangeCounts& other) {
    attempts += other.attempts;
    applied += other.applied;
    injected += other.injected;
    ejected += other.ejected;
    moved += other.moved;
    return *this;
  }
  // One more attempt and what it did.
  ChangeCounts& operator+=(const PhaseAttempt& attempt) {
    ++attempts;
    applied += attempt.applied ? 1 : 0;
    injected += attempt.injected;
    ejected += attempt.ejected;
    moved += attempt.moved;
    return *this;
  }
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_PHASES_CHANGE_COUNTS_H_

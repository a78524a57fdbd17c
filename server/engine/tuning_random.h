// The outcome record of a tuning phase's attempt; the tuning generator and its distributions are
// in random.h.
#ifndef DISKTUNE_SERVER_ENGINE_TUNING_RANDOM_H_
#define DISKTUNE_SERVER_ENGINE_TUNING_RANDOM_H_

#include <cstdint>

#include "server/engine/random.h"

namespace disktune {

// What one attempt of a tuning phase did to the packing. A change (the unit of the tuning speed
// figures) is one disk injected, ejected or moved. An attempt that changes nothing leaves the
// packing exactly as it was.
struct PhaseAttempt {
  bool applied = false;  // the packing changed
  int32_t injected = 0;  // net disks added
  int32_t ejected = 0;   // net disks removed
  int32_t moved = 0;     // disks that took a new position (a replaced disk counts as moved)
  int32_t changes() const { return injected + ejected + moved; }
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_TUNING_RANDOM_H_

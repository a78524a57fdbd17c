// What the tuning phases share: their generator (random.h) and their outcome records
// (change_counts.h).
#ifndef DISKTUNE_SERVER_ENGINE_PHASES_TUNING_RANDOM_H_
#define DISKTUNE_SERVER_ENGINE_PHASES_TUNING_RANDOM_H_

#include <cstdint>

#include "server/engine/base/random.h"
#include "server/engine/phases/change_counts.h"

namespace disktune {}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_PHASES_TUNING_RANDOM_H_

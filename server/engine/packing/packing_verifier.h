// Checks a packing against guide section 4: conflicts by a neighbour search in the background
// grid; coverage by the farthest points of D from the centres, which lie among the Voronoi
// (uniform) or power-diagram (variable radii) vertices in D, the crossings of its edges with the
// boundary of D, and the vertices of D.
#ifndef DISKTUNE_SERVER_ENGINE_PACKING_PACKING_VERIFIER_H_
#define DISKTUNE_SERVER_ENGINE_PACKING_PACKING_VERIFIER_H_

#include "absl/status/statusor.h"
#include "server/engine/base/run_control.h"
#include "server/engine/packing/packing.h"
#include "server/engine/packing/packing_stats.h"

namespace disktune {

// All figures of PackingStats, exactly as defined in the guide (within kEps). Fails only when
// `control` stops it or CGAL throws (as INTERNAL).
absl::StatusOr<PackingStats> VerifyPacking(const Packing& packing, const RunControl& control = {});

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_PACKING_PACKING_VERIFIER_H_

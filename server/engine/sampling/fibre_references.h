// The reference arrangements a fibre RVE is compared with (paper section 6.2): the hexagonal and
// square lattices that deterministic models use, and random sequential adsorption (RSA), the
// plain random placement that stalls near Vf 0.55. All on the torus [0, side)^2 as packings with
// sampling radius 2 R + g, so that the analysis code reads them as it reads a tuned RVE. None is
// maximal: they are references, never sessions.
#ifndef DISKTUNE_SERVER_ENGINE_SAMPLING_FIBRE_REFERENCES_H_
#define DISKTUNE_SERVER_ENGINE_SAMPLING_FIBRE_REFERENCES_H_

#include <cstdint>

#include "absl/status/statusor.h"
#include "server/engine/base/run_control.h"
#include "server/engine/packing/packing.h"

namespace disktune {

struct FibreReference {
  Packing packing;
  double fibre_radius = 0;
};

// About `fibre_count` fibres in rows of n_x, an even number n_y of rows with every other row
// shifted by half a spacing, n_x and n_y chosen so that the triangles are the closest to
// equilateral the square torus allows; R is chosen so that the Vf is exactly `volume_fraction`.
// INVALID_ARGUMENT when the fibres would overlap (Vf above what the lattice holds) or the inputs
// are out of range.
absl::StatusOr<FibreReference> HexagonalFibreLattice(double side, double volume_fraction,
                                                     int64_t fibre_count);

// n x n fibres on a square grid, n = round(sqrt(fibre_count)), R for the exact Vf.
absl::StatusOr<FibreReference> SquareFibreLattice(double side, double volume_fraction,
                                                  int64_t fibre_count);

// Fibres of radius R dropped at uniform random points one at a time, each kept when it is at
// least 2 R + g from every fibre kept before (the packing's conflict rule), until the Vf reaches
// `volume_fraction` or `max_attempts` drops were made (it jams below 0.55 for g = 0).
absl::StatusOr<FibreReference> RandomSequentialAdsorption(double side, double fibre_radius,
                                                          double min_gap, double volume_fraction,
                                                          int64_t max_attempts, uint64_t seed,
                                                          const RunControl& control = RunControl());

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_SAMPLING_FIBRE_REFERENCES_H_

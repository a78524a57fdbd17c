// The periodic representative volume element (RVE) of a fibre packing as Gmsh geometry: the
// square [0, L]^2 with every fibre (a disk of radius R) cut out of the matrix, fibres that cross
// the border cut into their pieces on each side, the border split where fibres cross it, and
// opposite border curves declared periodic, so that Gmsh meshes opposite sides alike and pairs
// their nodes. Plain C++: centres in, .geo text out.
#ifndef DISKTUNE_CLIENT_FIBRE_RVE_H_
#define DISKTUNE_CLIENT_FIBRE_RVE_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace disktune {

struct FibreRveOptions {
  // Mesh elements along a fibre's circumference (the mesh size is 2 pi R / this). 64 keeps the
  // straight-edged fibres' area within 0.2 % of the disks'.
  int elements_per_fibre = 64;
  // A comment line for the file's head (what the packing is).
  std::string title;
};

struct FibreRve {
  std::string geo;  // the Gmsh .geo text
  // The periodic window is shifted by (shift_x, shift_y) (mod L) from the packing's square, so
  // that no fibre circle is nearly tangent to the border or passes near a corner (slivers no mesh
  // resolves); the packing is the same periodic structure.
  double shift_x = 0;
  double shift_y = 0;
  // The smallest distance, over fibres, between a circle and a border line or corner it nearly
  // touches, in units of R (the larger the better for the mesh).
  double border_margin = 0;
  int64_t fibre_count = 0;
  // Surface tags: fibre_of_surface[s] is the fibre (0-based) of surface s, -1 for the matrix.
  std::vector<int64_t> fibre_of_surface;
  // The exact areas of the geometry (fibre pieces and matrix add up to L^2).
  double fibre_area = 0;
  double matrix_area = 0;
};

// `xy`: the fibre centres, 2 a fibre, in [0, side)^2. INVALID_ARGUMENT when side or the radius is
// not finite and positive, when 2 R >= side / 2, when a centre is outside the square or two
// fibres overlap (closer than 2 R (1 - 1e-9)).
absl::StatusOr<FibreRve> BuildFibreRve(const std::vector<double>& xy, double side,
                                       double fibre_radius, const FibreRveOptions& options = {});

}  // namespace disktune

#endif  // DISKTUNE_CLIENT_FIBRE_RVE_H_

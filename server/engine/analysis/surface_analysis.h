// Randomness figures of a surface packing (issue 13: Analyze on surface sessions): the radial
// distribution function g(r) with 3D (chordal) distances between centres of the surface, and the
// local bond-orientational order |psi6| in each centre's tangent plane. The periodogram has no
// surface counterpart here (it needs the periodic square's Fourier modes).
#ifndef DISKTUNE_SERVER_ENGINE_ANALYSIS_SURFACE_ANALYSIS_H_
#define DISKTUNE_SERVER_ENGINE_ANALYSIS_SURFACE_ANALYSIS_H_

#include "absl/status/statusor.h"
#include "server/engine/analysis/radial_distribution.h"
#include "server/engine/base/run_control.h"
#include "server/engine/domain/surface_mesh.h"
#include "server/engine/packing/surface_packing.h"

namespace disktune {

// g(r_k) = C_k / (N_ref (N - 1) / A * pi (r_k+^2 - r_k-^2)) as for the plane, with A the
// surface's area, d_hex = HexagonalSpacing(A, N), and C_k the ordered pairs (i, j), i a reference
// centre, whose 3D distance lies in bin k. The ideal-gas count is the flat annulus's: exact on a
// sphere (the surface within chordal distance c of a point of a sphere has area pi c^2,
// Archimedes), within O((c / curvature radius)^2) elsewhere while the chordal ball meets one
// sheet of the surface.
// - Closed surface: every centre is a reference.
// - Open surface (with boundary edges): the reduced-sample (border) estimator, as for a polygon:
//   only centres farther than max_distance * d_hex (in 3D) from every boundary edge are
//   references; FAILED_PRECONDITION when none is (lower max_distance).
// options.shrink_to_fit is unused (no period to fit in). Needs N >= 2 (FAILED_PRECONDITION).
// INVALID_ARGUMENT for options out of range; StopStatus() of `control` when told to stop.
absl::StatusOr<RadialDistribution> ComputeSurfaceRadialDistribution(
    const SurfaceMesh& mesh, const SurfacePacking& packing,
    const RadialDistributionOptions& options = {}, const RunControl& control = RunControl());

// The mean over centres of |psi6_j|, psi6_j = (1/6) sum over j's 6 nearest centres k (3D
// distance) of exp(6 i theta_jk), theta_jk the angle of p_k - p_j projected on the plane of the
// input triangle j lies on (its tangent plane), measured from any direction of that plane: |psi6_j|
// does not depend on the direction, psi6_j itself does. So there is no global psi6 on a surface:
// the tangent planes' directions cannot be compared from one centre to another (on a sphere no
// field of directions is continuous everywhere). Needs >= 7 centres (FAILED_PRECONDITION).
// StopStatus() of `control` when told to stop.
absl::StatusOr<double> SurfaceMeanLocalPsi6(const SurfaceMesh& mesh, const SurfacePacking& packing,
                                            const RunControl& control = RunControl());

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_ANALYSIS_SURFACE_ANALYSIS_H_

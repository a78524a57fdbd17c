// Non-obtuse tuning on a surface domain (issue 13 item 4, paper section 6.1): tunes a maximal
// surface packing (uniform radius r, centres on the triangle mesh S) until its restricted
// Delaunay mesh (mesh/restricted_delaunay_mesh.h) has no obtuse triangle. The planar tuner's
// design (non_obtuse_tuner.h, obtuse_repair.h) carried to S: passes over the vertices of obtuse
// triangles, and for each one relocation, then ejection (neighbour attraction), then injection
// (a disk at the triangle's triple point, the restricted Voronoi vertex, its holders removed and
// the void they leave filled at its farthest points), then local resampling, each kept only when
// the obtuse triangles around it get fewer (or, as many, less obtuse in sum), otherwise undone.
//
// Every centre stays on S: a moved or new centre is the nearest point of the input triangles to
// its 3D target. Every kept operation leaves the packing conflict-free (no two centres closer
// than r, 3D distance) and maximal (every point of S within r (1 + kEps) of a centre), checked on
// the restricted Voronoi cells of the input triangles near the change ("a local void is
// restricted to the input triangulation"), and the live mesh edge-manifold there; so the tuning
// may stop anywhere. The live cells follow the restricted Delaunay mesh's thin-part rule
// (CellPieces: a centre's cell is its piece connected to the centre) near the triangles where S
// is two sheets close together or folds back, so that the live mesh is the one GetMesh builds.
// Deterministic for (mesh, packing, options), however Run is sliced. The live packing and its
// operations are shared with SurfaceDensityTuner (surface_tuning.cc).
//
// Variable sizing (issue 13, per-vertex radii; Create with the SurfaceSizing): the same passes and
// operations, each moved or new disk given the sizing's radius at its centre, with the surface
// verifier's variable rules: a centre is put only where no other disk holds it (|x - p_j| >= r_j,
// so |p_i - p_j| >= min(r_i, r_j)), maximal on the restricted power diagram (the input triangles
// clipped by radical planes; every cell vertex within r_i (1 + kEps) of its centre), and the live
// mesh its dual, the restricted Delaunay mesh GetMesh builds for a variable packing. Reaches are
// measured in R, the sizing's largest radius. The figures' edge unit is the initial packing's
// largest radius.
#ifndef DISKTUNE_SERVER_ENGINE_NONOBTUSE_SURFACE_NON_OBTUSE_TUNER_H_
#define DISKTUNE_SERVER_ENGINE_NONOBTUSE_SURFACE_NON_OBTUSE_TUNER_H_

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "server/engine/base/run_control.h"
#include "server/engine/domain/surface_mesh.h"
#include "server/engine/domain/surface_sizing.h"
#include "server/engine/geometry/geometry3.h"
#include "server/engine/mesh/mesh_quality.h"
#include "server/engine/nonobtuse/non_obtuse_tuner.h"
#include "server/engine/packing/surface_packing.h"

namespace disktune {

// An obtuse triangle left on the surface: its centres (indices in the final packing), corners
// and largest angle.
struct SurfaceObtuseTriangle {
  std::array<int32_t, 3> vertex;
  std::array<Point3, 3> corner;
  double max_angle_deg = 0;
};

struct SurfaceNonObtuseResult {
  NonObtuseStop stop = NonObtuseStop::kNonObtuse;
  NonObtuseProgress progress;  // density: N pi (r / 2)^2 / area(S), as the surface verifier's
  // The figures (SurfaceMeshQuality, edge unit r) of the restricted Delaunay mesh of the packing
  // before and after: the mesh GetMesh builds, recomputed from the final centres.
  MeshQuality initial_quality;
  MeshQuality final_quality;
  std::vector<SurfaceObtuseTriangle> obtuse_left;  // at most kMaxTrianglesReported
  std::string reason;                              // when some are left
};

class SurfaceNonObtuseTuner {
 public:
  // Builds the live mesh of `packing` on `mesh` (which must be maximal and conflict-free, as the
  // sampler leaves it). INVALID_ARGUMENT for negative budgets or a packing whose triangles do not
  // index `mesh`; FAILED_PRECONDITION for fewer than 4 centres or when the restricted Delaunay
  // mesh is not a 2-manifold of the input's topology (the sampling is too coarse: its message).
  static absl::StatusOr<SurfaceNonObtuseTuner> Create(const SurfaceMesh& mesh,
                                                      const SurfacePacking& packing,
                                                      const NonObtuseOptions& options,
                                                      const RunControl& control = {}) {
    return CreateWith(mesh, nullptr, packing, options, control);
  }
  // Variable sizing (packing.radii filled, r_i = sizing.RadiusAt(p_i) as the variable surface
  // sampler leaves them; INVALID_ARGUMENT otherwise): the same on sizing.mesh(), every moved or
  // new disk getting the sizing's radius at its centre, and the surface verifier's variable rules
  // (a centre is put only where no other disk holds it; coverage on the restricted power
  // diagram). The overload above refuses a variable packing (INVALID_ARGUMENT).
  static absl::StatusOr<SurfaceNonObtuseTuner> Create(const SurfaceSizing& sizing,
                                                      const SurfacePacking& packing,
                                                      const NonObtuseOptions& options,
                                                      const RunControl& control = {}) {
    return CreateWith(sizing.mesh(), &sizing, packing, options, control);
  }

  SurfaceNonObtuseTuner(SurfaceNonObtuseTuner&&) noexcept;
  SurfaceNonObtuseTuner& operator=(SurfaceNonObtuseTuner&&) noexcept;
  ~SurfaceNonObtuseTuner();

  // Runs until a stop or until `slice_end`: a result when it stopped, nullopt when only the slice
  // ended (call again). After either, packing() is the tuned packing so far (conflict-free and
  // maximal). An error only when the final mesh cannot be built.
  absl::StatusOr<std::optional<SurfaceNonObtuseResult>> Run(
      const RunControl& control, RunControl::Clock::time_point slice_end);
  absl::StatusOr<SurfaceNonObtuseResult> RunToStop(const RunControl& control);

  // The packing now, its centres in a dense order (removed centres dropped, the others in their
  // order, new ones after).
  SurfacePacking packing() const;
  const NonObtuseProgress& progress() const { return progress_; }

 private:
  struct State;
  explicit SurfaceNonObtuseTuner(std::unique_ptr<State> state);
  // Both Create overloads: `sizing` null for a uniform packing.
  static absl::StatusOr<SurfaceNonObtuseTuner> CreateWith(const SurfaceMesh& mesh,
                                                          const SurfaceSizing* sizing,
                                                          const SurfacePacking& packing,
                                                          const NonObtuseOptions& options,
                                                          const RunControl& control);
  bool StartPass();
  absl::StatusOr<SurfaceNonObtuseResult> Finish(NonObtuseStop stop);

  std::unique_ptr<State> state_;
  NonObtuseProgress progress_;
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_NONOBTUSE_SURFACE_NON_OBTUSE_TUNER_H_

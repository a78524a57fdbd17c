// Density tuning on a surface domain (issue 13 item 4; paper sections 2 and 3 carried to S, "a
// local void is restricted to the input triangulation"). Towards a higher density: void-diameter
// injection (a disk at the corner of the largest of a few voids drawn: the restricted Voronoi
// vertex farthest from its centres; the disks holding it are removed and what they leave
// uncovered is filled at its farthest points; kept when the disks grew in number), then
// neighbour-repeller injection (the neighbours of a loose disk pushed away from it one by one
// until a gap opens, filled as above; void-diameter injection at the disk when none opens).
// Towards a lower one: void-diameter (sifted-disk) ejection (a disk and a neighbour replaced by
// one disk covering the corners of their void), then neighbour-attractor ejection (a disk from a
// dense spot removed and its neighbours drawn towards it; kept when its void stays covered).
// Every kept operation leaves the packing conflict-free and maximal, checked on the restricted
// Voronoi cells of the input triangles near it as the surface non-obtuse tuner does (it shares
// that machinery: surface_tuning.cc). Variable sizing (Create with the SurfaceSizing): the four
// phases with each disk's own radius (moved and new disks get the sizing's), the rules and cells
// of the surface non-obtuse tuner's variable sizing, density sum pi (r_i / 2)^2 / area(S).
#ifndef DISKTUNE_SERVER_ENGINE_NONOBTUSE_SURFACE_DENSITY_TUNER_H_
#define DISKTUNE_SERVER_ENGINE_NONOBTUSE_SURFACE_DENSITY_TUNER_H_

#include <memory>
#include <optional>

#include "absl/status/statusor.h"
#include "server/engine/base/run_control.h"
#include "server/engine/domain/surface_mesh.h"
#include "server/engine/domain/surface_sizing.h"
#include "server/engine/packing/surface_packing.h"
#include "server/engine/tuning/density_tuner.h"

namespace disktune {

class SurfaceDensityTuner {
 public:
  // `options` as for DensityTuner: target_density in [kSparsestDensity, kDensestDensity] and
  // budgets >= 0 (INVALID_ARGUMENT otherwise); phase unset (the direction's two phases in order,
  // the next when one stalls by DensityTuner's stall rule: stall_window_min, stall_window_per_disk,
  // stall_progress_per_disk; saturated when the last stalls), or one of the four above in the
  // target's direction (INVALID_ARGUMENT the wrong way; UNIMPLEMENTED for crystal growth, not
  // carried to surfaces), saturated when it stalls. The hand-over yields, tiling and threads are
  // not used. The packing must be maximal and conflict-free on `mesh`.
  static absl::StatusOr<SurfaceDensityTuner> Create(const SurfaceMesh& mesh,
                                                    const SurfacePacking& packing,
                                                    const TuningOptions& options,
                                                    const RunControl& control = {}) {
    return CreateWith(mesh, nullptr, packing, options, control);
  }
  // Variable sizing (packing.radii filled, r_i = sizing.RadiusAt(p_i) as the variable surface
  // sampler leaves them; INVALID_ARGUMENT otherwise): the same on sizing.mesh(), every moved or
  // new disk getting the sizing's radius at its centre, and the surface verifier's variable rules
  // (a centre is put only where no other disk holds it; coverage on the restricted power
  // diagram). The overload above refuses a variable packing (INVALID_ARGUMENT).
  static absl::StatusOr<SurfaceDensityTuner> Create(const SurfaceSizing& sizing,
                                                    const SurfacePacking& packing,
                                                    const TuningOptions& options,
                                                    const RunControl& control = {}) {
    return CreateWith(sizing.mesh(), &sizing, packing, options, control);
  }

  SurfaceDensityTuner(SurfaceDensityTuner&&) noexcept;
  SurfaceDensityTuner& operator=(SurfaceDensityTuner&&) noexcept;
  ~SurfaceDensityTuner();

  // Runs until a stop or `slice_end`: a result when it stopped (the target within one disk's
  // worth of density, pi r^2 / 4 / area, or saturated, a budget, cancelled, the deadline),
  // nullopt when only the slice ended. packing() is the packing so far either way.
  absl::StatusOr<std::optional<TuningResult>> Run(const RunControl& control,
                                                  RunControl::Clock::time_point slice_end);
  absl::StatusOr<TuningResult> RunToStop(const RunControl& control);

  SurfacePacking packing() const;
  const TuningProgress& progress() const { return progress_; }

 private:
  struct State;
  explicit SurfaceDensityTuner(std::unique_ptr<State> state);
  // Both Create overloads: `sizing` null for a uniform packing.
  static absl::StatusOr<SurfaceDensityTuner> CreateWith(const SurfaceMesh& mesh,
                                                        const SurfaceSizing* sizing,
                                                        const SurfacePacking& packing,
                                                        const TuningOptions& options,
                                                        const RunControl& control);
  TuningResult Finish(TuningStop stop);

  std::unique_ptr<State> state_;
  TuningProgress progress_;
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_NONOBTUSE_SURFACE_DENSITY_TUNER_H_

// Non-obtuse tuning (paper section 6.1, Figures 9 and 10, Table 3): tunes a maximal packing until
// its Delaunay mesh (DelaunayMesh: periodic on the torus, constrained in a boundary-conforming
// polygon) has no obtuse triangle, by relocation, then ejection, then injection aimed at the
// vertices of obtuse triangles (ObtuseRepair), re-triangulating locally (LiveTriangulation).
// It works in passes over the obtuse triangles left; every kept operation leaves the packing
// conflict-free and maximal, so it may stop anywhere. Where a triangle cannot be repaired (its
// vertices pinned, say at a sharp polygon corner), it stops and says why.
#ifndef DISKTUNE_SERVER_ENGINE_NONOBTUSE_NON_OBTUSE_TUNER_H_
#define DISKTUNE_SERVER_ENGINE_NONOBTUSE_NON_OBTUSE_TUNER_H_

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "server/engine/base/run_control.h"
#include "server/engine/mesh/mesh_quality.h"
#include "server/engine/nonobtuse/forced_subsegments.h"
#include "server/engine/nonobtuse/sharp_corners.h"
#include "server/engine/packing/packing.h"
#include "server/engine/phases/change_counts.h"

namespace disktune {

struct NonObtuseOptions {
  // Budgets; 0 means none. An attempt is one obtuse triangle worked on.
  int64_t max_attempts = 0;
  int64_t max_changes = 0;
  std::chrono::nanoseconds max_duration{0};
  uint64_t seed = 0;
  // Passes over the obtuse triangles left before giving up on them.
  int max_passes = 120;
  // Passes in a row that repair nothing before giving up on what is left.
  int max_idle_passes = 3;
  // Then, on the torus, passes of Lloyd steps over every disk (ObtuseRepair::Relax) that leave
  // the mesh no more obtuse: they bring the spectrum's low-frequency power, which the repairs'
  // ejections raise, back to the MPS's or below. 0 turns them off.
  int relax_passes = 1;
};

enum class NonObtuseStop {
  kNonObtuse,   // no obtuse triangle is left
  kObtuseLeft,  // some cannot be repaired: NonObtuseResult::reason says why
  kBudgetExhausted,
  kCancelled,
  kDeadlineExceeded,
};
std::string_view NonObtuseStopName(NonObtuseStop stop);

// The counters of a tuning so far. The ChangeCounts count disks injected, ejected and moved.
struct NonObtuseProgress : ChangeCounts {
  int64_t relocations = 0;  // operations kept, by kind
  int64_t ejections = 0;
  int64_t injections = 0;
  int64_t resamplings = 0;
  int64_t relaxations = 0;  // Lloyd steps kept (counted in moved, not in relocations)
  int64_t passes = 0;
  int64_t disk_count = 0;
  double density = 0;
  int64_t obtuse_count = 0;  // in the live mesh
  double max_angle_deg = 0;  // the largest angle of the mesh at the last pass's start (or end)
  double elapsed_seconds = 0;
};

// An obtuse triangle left: its disks (indices in the final packing) and corners, and its largest
// angle.
struct ObtuseTriangle {
  std::array<int32_t, 3> vertex;
  std::array<Point2, 3> corner;
  double max_angle_deg = 0;
};

struct NonObtuseResult {
  NonObtuseStop stop = NonObtuseStop::kNonObtuse;
  NonObtuseProgress progress;
  // The mesh figures of the packing before the tuning and after it (DelaunayMesh of the final
  // centres, not the live mesh: what GetMesh reports).
  MeshQuality initial_quality;
  MeshQuality final_quality;
  // The obtuse triangles of the final mesh (at most kMaxTrianglesReported), and, when some are
  // left, why: which are at corners or beside sub-segments that force them (sharp_corners,
  // forced_subsegments), which are pinned in place by
  // the boundary and which resisted every operation.
  std::vector<ObtuseTriangle> obtuse_left;
  std::string reason;
  // The polygon corners at which every valid packing keeps an obtuse triangle (a lower bound on
  // what any tuning can leave), whatever this tuning reached.
  std::vector<SharpCorner> sharp_corners;
  // The boundary sub-segments beside which every valid packing with these pinned disks keeps an
  // obtuse triangle (forced_subsegments.h).
  std::vector<ForcedSubsegment> forced_subsegments;
};

inline constexpr size_t kMaxTrianglesReported = 1000;

class NonObtuseTuner {
 public:
  // Builds the live mesh of `packing` and its initial figures. FAILED_PRECONDITION for a polygon
  // packing without pinned disks (the mesh must conform to the boundary), an empty packing or a
  // torus smaller than 8 r_max; INVALID_ARGUMENT for negative budgets; the mesh's errors.
  static absl::StatusOr<NonObtuseTuner> Create(const Packing& packing,
                                               const NonObtuseOptions& options,
                                               const RunControl& control = {});

  NonObtuseTuner(NonObtuseTuner&&) noexcept;
  NonObtuseTuner& operator=(NonObtuseTuner&&) noexcept;
  ~NonObtuseTuner();

  // Runs until a stop or until `slice_end`: a result when it stopped, nullopt when only the slice
  // ended (call again). The packing must be the one given to Create, unchanged in between. An
  // error only when the final mesh cannot be built (out of memory, a CGAL failure).
  absl::StatusOr<std::optional<NonObtuseResult>> Run(Packing& packing, const RunControl& control,
                                                     RunControl::Clock::time_point slice_end);
  // Runs to a stop.
  absl::StatusOr<NonObtuseResult> RunToStop(Packing& packing, const RunControl& control);

  const NonObtuseProgress& progress() const { return progress_; }

 private:
  struct State;
  explicit NonObtuseTuner(std::unique_ptr<State> state);
  // Collects the obtuse faces of the live mesh for the next pass; false when there are none.
  bool StartPass(const Packing& packing);
  // The next Lloyd pass (every disk, shuffled) on the torus, ending in `stop`; false when they
  // are done or off.
  bool StartRelaxPass(const Packing& packing, NonObtuseStop stop);
  absl::StatusOr<NonObtuseResult> Finish(const Packing& packing, NonObtuseStop stop,
                                         const RunControl& control);

  std::unique_ptr<State> state_;
  NonObtuseProgress progress_;
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_NONOBTUSE_NON_OBTUSE_TUNER_H_

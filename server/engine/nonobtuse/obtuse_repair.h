// The three operations of non-obtuse tuning (paper section 6.1), aimed at one obtuse triangle of
// the live mesh, in the paper's order:
//   1. relocation: the vertex at the obtuse angle moves out of the opposite edge's circle (the
//      circle on that edge as diameter), or to another position that still covers its void;
//      then the same for the triangle's other two vertices;
//   2. ejection: the obtuse vertex is removed and its neighbours are attracted to cover its void
//      (neighbour-attractor ejection, section 3);
//   3. injection: a disk is placed at the triangle's circumcentre (the Voronoi vertex the obtuse
//      angle leaves empty), the disks holding it are removed, and what they leave uncovered is
//      filled by void-diameter injection (section 2);
//   4. local resampling (ours, for the few triangles the three leave): the mobile disks near the
//      triangle are removed and their void is filled again by random darts, then by
//      void-diameter injection; a new random draw on each try, so that a configuration none of
//      the single moves improves can still be left.
// An operation is kept only when the obtuse triangles around it get fewer (or, as many, less
// obtuse in sum); otherwise it is undone. Each keeps the packing conflict-free and maximal (every
// new or moved centre lies in no other disk and covers the void it must), pinned disks and
// vertices on boundary sub-segments never move, and the live mesh mirrors every change.
#ifndef DISKTUNE_SERVER_ENGINE_NONOBTUSE_OBTUSE_REPAIR_H_
#define DISKTUNE_SERVER_ENGINE_NONOBTUSE_OBTUSE_REPAIR_H_

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "server/engine/nonobtuse/live_triangulation.h"
#include "server/engine/packing/packing.h"
#include "server/engine/phases/eject_neighbor_attractor.h"
#include "server/engine/phases/tuning_random.h"
#include "server/engine/phases/void_corners.h"

namespace disktune {

// The obtuse triangles of a set of mesh faces: how many, and the sum of their largest angles'
// excess over 90 degrees. Ordered: fewer first, then less excess.
struct ObtuseTally {
  int64_t count = 0;
  double excess_deg = 0;
  // The smallest and largest angles of all the faces counted over (obtuse or not).
  double min_deg = 180;
  double max_deg = 0;
  // Strictly better than `other`: fewer, or as many and less obtuse by more than round-off.
  bool Improves(const ObtuseTally& other) const {
    return count < other.count || (count == other.count && excess_deg < other.excess_deg - 1e-7);
  }
};

// The index (0, 1, 2) of the face's obtuse corner, or -1 when the face is not obtuse
// (IsObtuseTriangle, the one rule of server/engine/geometry/obtuse.h); *largest_deg gets its
// largest angle.
int ObtuseCorner(const MeshFace& face, double* largest_deg = nullptr);

enum class RepairKind { kNone, kRelocation, kEjection, kInjection, kResampling };

struct RepairOutcome {
  RepairKind kind = RepairKind::kNone;
  PhaseAttempt attempt;       // what changed in the packing
  int64_t obtuse_change = 0;  // obtuse triangles after minus before (< 0 when kept)
};

struct ObtuseRepairOptions {
  // Positions drawn in the region that covers a vertex's void, after the pushes out of the
  // opposite edge's circle (those that mend the angle are tried), times the effort.
  int relocation_samples = 16;
  // An injection that would need more new disks than this is undone.
  int max_new_disks = 32;
  // Local resampling: from this effort on (a later pass), this many draws times the effort, over
  // the disks within a reach of the circumcentre that grows from 1.2 to 3 r_max over the draws (a
  // wider region frees more of the configuration), at most resampling_disks of them.
  int resampling_from_effort = 2;
  int resampling_tries = 16;
  int resampling_disks = 24;
  int kick_from_effort = 2;
};

class ObtuseRepair {
 public:
  // For packings on `packing`'s domain and sizing (see VoidCornerFinder::Create).
  static absl::StatusOr<ObtuseRepair> Create(const Packing& packing,
                                             const ObtuseRepairOptions& options = {});

  // Tries the operations in order on the obtuse face `face` of `mesh` (corner `obtuse` obtuse)
  // until one is kept; `effort` >= 1 multiplies the relocation samples. The packing must be
  // conflict-free and maximal and `mesh` its live mesh; both stay so.
  RepairOutcome Repair(Packing& packing, LiveTriangulation& mesh, const MeshFace& face, int obtuse,
                       int effort, TuningRng& rng);

  // A Lloyd step for disk c of a torus packing, after the repairs: c moves towards the centroid
  // of its Voronoi cell (all the way, or half, or a quarter: the first that still covers c's void
  // and is placeable), kept when the faces near it get no more obtuse. The repairs' ejections
  // leave the density uneven at random spots, which raises the spectrum's low-frequency power
  // above the MPS's; a pass of these evens it out without changing the disk count. False (and
  // nothing changed) for a pinned or fixed disk, on a polygon, or when no step is kept.
  bool Relax(Packing& packing, LiveTriangulation& mesh, int32_t c, RepairOutcome* out);

  // The obtuse faces with a vertex within `reach` of x (stored position).
  ObtuseTally TallyNear(const Packing& packing, const LiveTriangulation& mesh, Point2 x,
                        double reach) const;

 private:
  ObtuseRepair(VoidCornerFinder finder, NeighborAttractorEjection attractor,
               const ObtuseRepairOptions& options)
      : finder_(std::move(finder)), attractor_(std::move(attractor)), options_(options) {}

  // Disk c moves somewhere that covers its void and makes the faces near it less obtuse.
  bool Relocate(Packing& packing, LiveTriangulation& mesh, int32_t c, const MeshFace& face,
                int obtuse, int effort, TuningRng& rng, RepairOutcome* out);
  bool Eject(Packing& packing, LiveTriangulation& mesh, int32_t p, TuningRng& rng,
             RepairOutcome* out);
  bool Inject(Packing& packing, LiveTriangulation& mesh, const MeshFace& face, int obtuse,
              TuningRng& rng, RepairOutcome* out);
  // The mobile disks within reach_radii of the face's circumcentre, or of its obtuse vertex when
  // `at_vertex` (a pinned one: the disks around it must change for it to get another neighbour),
  // drawn again.
  // `seeds` (points of the face's frame) are placed first, before the random darts; none of the
  // new disks then lies within r/2 of the boundary.
  bool Resample(Packing& packing, LiveTriangulation& mesh, const MeshFace& face, int obtuse,
                double reach_radii, int slack, bool at_vertex, std::span<const Point2> seeds,
                TuningRng& rng, RepairOutcome* out);
  // Relocations of added_ disks at the obtuse faces around them, each kept only when it makes
  // its faces less obtuse, a few rounds: a random fill leaves obtuse triangles at an MPS's rate,
  // which single moves mend, so that a draw is judged on what it makes possible.
  void Polish(Packing& packing, LiveTriangulation& mesh, TuningRng& rng);
  // Removes `holders` (sorted, largest index first) and returns their stored centres; added_ is
  // cleared for the disks that replace them.
  std::vector<Point2> RemoveHolders(Packing& packing, LiveTriangulation& mesh,
                                    std::vector<int32_t>& holders);
  // Undoes a replacement: removes added_ and puts the removed centres back (at new indices).
  // Returns false, for `return UndoReplacement(...)` in the operations.
  bool UndoReplacement(Packing& packing, LiveTriangulation& mesh, std::span<const Point2> removed);
  // Keeps a replacement of `taken` disks by added_: fills *out (a disk put for one taken counts
  // as moved) and returns true.
  bool KeepReplacement(RepairKind kind, size_t taken, int64_t obtuse_change, RepairOutcome* out);
  // Whether the stored point x may take disk `moving`'s centre (or a new one, moving = -1):
  // in D, not on the mesh's vertices or constraints, in no other disk.
  bool Placeable(const Packing& packing, const LiveTriangulation& mesh, Point2 x,
                 int32_t moving) const;
  // Whether a disk centred at the local point x (frame of void_) covers void_.
  bool CoversVoid(const Packing& packing, Point2 x) const;
  // The reach of the faces a change at distance d from a point may alter.
  double FaceReach(const Packing& packing, double d) const;

  VoidCornerFinder finder_;
  NeighborAttractorEjection attractor_;
  ObtuseRepairOptions options_;
  LocalVoid void_;  // scratch
  mutable std::vector<int32_t> vertices_;
  std::vector<std::pair<int32_t, Point2>> undo_;  // scratch
  std::vector<int32_t> added_;
  std::vector<int32_t> edges_;  // scratch
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_NONOBTUSE_OBTUSE_REPAIR_H_

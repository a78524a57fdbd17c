// The Delaunay mesh of a packing kept alive through the packing's changes (paper section 6.1:
// "re-triangulate locally"): the periodic Delaunay triangulation on the torus, the constrained
// Delaunay triangulation with the boundary sub-segments between pinned disks in a
// boundary-conforming polygon, the same meshes DelaunayMesh builds from scratch. The caller mirrors
// every Packing change here, right after (Add, Move) or right before (Remove) making it.
// CGAL stays in the .cc file; this header shows plain values only.
#ifndef DISKTUNE_SERVER_ENGINE_NONOBTUSE_LIVE_TRIANGULATION_H_
#define DISKTUNE_SERVER_ENGINE_NONOBTUSE_LIVE_TRIANGULATION_H_

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "absl/functional/function_ref.h"
#include "absl/status/statusor.h"
#include "server/engine/base/run_control.h"
#include "server/engine/geometry/geometry.h"
#include "server/engine/packing/packing.h"

namespace disktune {

// A triangle of the mesh: disk indices and corners, counter-clockwise, unwrapped on the torus (the
// corners lie within a period of each other).
struct MeshFace {
  std::array<int32_t, 3> vertex;
  std::array<Point2, 3> corner;
};

class LiveTriangulation {
 public:
  // The triangulation of `packing`'s centres: a torus packing, or a polygon packing with pinned
  // disks (boundary-conforming). FAILED_PRECONDITION for a polygon without pinned disks (its mesh
  // has no boundary edges to conform to) or a torus packing too sparse for a periodic
  // triangulation; INVALID_ARGUMENT for coincident centres; CANCELLED / DEADLINE_EXCEEDED from
  // `control`; INTERNAL when CGAL throws.
  static absl::StatusOr<LiveTriangulation> Build(const Packing& packing,
                                                 const RunControl& control = {});

  LiveTriangulation(LiveTriangulation&&) noexcept;
  LiveTriangulation& operator=(LiveTriangulation&&) noexcept;
  ~LiveTriangulation();

  // Whether a centre may be placed at the stored point p: it is no vertex already and, in a
  // constrained mesh, lies on no boundary sub-segment (a vertex there would split it, and could
  // never be moved again).
  bool CanPlace(const Packing& packing, Point2 p) const;
  // Whether disk i may be moved or removed: false for a vertex on a boundary sub-segment.
  bool Mobile(int32_t i) const;
  // False once a change left the torus triangulation more than one sheet (too sparse); undo it.
  bool valid() const;

  // Mirrors of the Packing changes (each walks from the nearest vertex: local work).
  void Added(const Packing& packing, int32_t i);
  void Moved(const Packing& packing, int32_t i);
  // Before packing.Remove(i): the last disk takes index i afterwards, here too.
  void Removing(const Packing& packing, int32_t i);

  // Calls f once for every mesh face (in D) incident to one of `vertices`.
  void ForEachFaceAround(const Packing& packing, std::span<const int32_t> vertices,
                         absl::FunctionRef<void(const MeshFace&)> f) const;
  // Calls f for every mesh face (in D).
  void ForEachFace(const Packing& packing, absl::FunctionRef<void(const MeshFace&)> f) const;

  // The disks, since the last call (or Build), that a change put in (Added, Moved) or that were
  // neighbours of a disk taken out (Moved, Removing), undone changes too, in index order (indices
  // follow the removals' swaps). Every face made since then is incident to one of them, so a scan
  // of the faces around these (and around the faces known before) finds every new face without a
  // scan of the whole mesh.
  std::vector<int32_t> TakeTouched();

  // The triangulation behind the interface (in the .cc file, with CGAL).
  struct Impl;

 private:
  explicit LiveTriangulation(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_NONOBTUSE_LIVE_TRIANGULATION_H_

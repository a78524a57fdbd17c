#include "server/engine/nonobtuse/live_triangulation.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Spatial_sort_traits_adapter_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <CGAL/property_map.h>
#include <CGAL/spatial_sort.h>

#include <algorithm>
#include <exception>
#include <limits>
#include <new>
#include <numeric>
#include <type_traits>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "server/engine/geometry/cgal_triangulations.h"
#include "server/engine/sampling/boundary_sampling.h"

namespace disktune {
namespace {

using cgal::Kernel;
using cgal::PeriodicDelaunay;
using cgal::PeriodicTraits;

using ConstrainedVb = CGAL::Triangulation_vertex_base_with_info_2<int32_t, Kernel>;
using ConstrainedTds =
    CGAL::Triangulation_data_structure_2<ConstrainedVb,
                                         CGAL::Constrained_triangulation_face_base_2<Kernel>>;
using ConstrainedDelaunay =
    CGAL::Constrained_Delaunay_triangulation_2<Kernel, ConstrainedTds, CGAL::Exact_predicates_tag>;

// The insertion order: spatially sorted, so that each insertion starts next to the last one.
std::vector<int32_t> SortedOrder(const Packing& packing) {
  using Site = std::pair<Kernel::Point_2, int32_t>;
  std::vector<Site> sites;
  sites.reserve(packing.size());
  for (int32_t i = 0; i < packing.size(); ++i) {
    sites.emplace_back(Kernel::Point_2(packing.center(i).x, packing.center(i).y), i);
  }
  CGAL::spatial_sort(
      sites.begin(), sites.end(),
      CGAL::Spatial_sort_traits_adapter_2<Kernel, CGAL::First_of_pair_property_map<Site>>());
  std::vector<int32_t> order;
  order.reserve(sites.size());
  for (const Site& s : sites) order.push_back(s.second);
  return order;
}

absl::Status CoincidentError() {
  return absl::InvalidArgumentError(
      "two disks have the same centre; a mesh needs distinct centres");
}

}  // namespace

struct LiveTriangulation::Impl {
  virtual ~Impl() = default;
  virtual bool CanPlace(const Packing& packing, Point2 p) const = 0;
  virtual bool Mobile(int32_t i) const = 0;
  virtual bool valid() const = 0;
  virtual void Added(const Packing& packing, int32_t i) = 0;
  virtual void Moved(const Packing& packing, int32_t i) = 0;
  virtual void Removing(const Packing& packing, int32_t i) = 0;
  virtual void ForEachFaceAround(const Packing& packing, std::span<const int32_t> vertices,
                                 absl::FunctionRef<void(const MeshFace&)> f) const = 0;
  virtual void ForEachFace(const Packing& packing,
                           absl::FunctionRef<void(const MeshFace&)> f) const = 0;
  virtual std::vector<int32_t> TakeTouched() = 0;
};

namespace {

// What the two triangulations share: the disk index -> vertex map and the local face walk.
template <typename T>
class TriangulationImpl : public LiveTriangulation::Impl {
 public:
  using Vertex_handle = typename T::Vertex_handle;
  using Face_handle = typename T::Face_handle;

  bool Mobile(int32_t i) const override {
    if constexpr (std::is_same_v<T, ConstrainedDelaunay>) {
      return !t_.are_there_incident_constraints(handles_[i]);
    }
    return true;
  }

  void Added(const Packing& packing, int32_t i) override {
    const Point2 p = packing.center(i);
    const Vertex_handle v = t_.insert(typename T::Point(p.x, p.y), StartNear(packing, p, i));
    v->info() = i;
    if (static_cast<size_t>(i) >= handles_.size()) {
      handles_.resize(i + 1);
      touched_.resize(i + 1);
    }
    handles_[i] = v;
    touched_[i] = 1;
  }

  void Moved(const Packing& packing, int32_t i) override {
    const Vertex_handle v = handles_[i];
    const Face_handle f = v->face();
    const Vertex_handle near = f->vertex((f->index(v) + 1) % 3);
    TouchNeighbours(packing, v);
    t_.remove(v);
    const Point2 p = packing.center(i);
    Face_handle start;
    if constexpr (std::is_same_v<T, ConstrainedDelaunay>) {
      if (!t_.is_infinite(near)) start = near->face();
    } else {
      start = near->face();
    }
    const Vertex_handle w = t_.insert(typename T::Point(p.x, p.y), start);
    w->info() = i;
    handles_[i] = w;
    touched_[i] = 1;
  }

  void Removing(const Packing& packing, int32_t i) override {
    TouchNeighbours(packing, handles_[i]);
    t_.remove(handles_[i]);
    const auto last = static_cast<int32_t>(packing.size()) - 1;
    if (i != last) {
      handles_[i] = handles_[last];
      handles_[i]->info() = i;
      touched_[i] = touched_[last];
    }
    handles_.resize(last);
    touched_.resize(last);
  }

  std::vector<int32_t> TakeTouched() override {
    std::vector<int32_t> touched;
    for (size_t i = 0; i < touched_.size(); ++i) {
      if (touched_[i] != 0) touched.push_back(static_cast<int32_t>(i));
    }
    std::fill(touched_.begin(), touched_.end(), 0);
    return touched;
  }

  void ForEachFaceAround(const Packing& packing, std::span<const int32_t> vertices,
                         absl::FunctionRef<void(const MeshFace&)> f) const override {
    // In the order met around the vertices, each once. Not sorted by handle: a handle is an
    // address, whose order depends on what the process allocated before, and the repairs must
    // not (the same packing and seed tune alike in any process).
    // A face is met first around the earliest of the listed vertices it has: it is kept there
    // and skipped around the later ones, which a mark a disk (its place in the list, stamped
    // with the call) tells, three array reads a face. A set of the faces met (and a linear
    // search before it) cost a fifth of a tuning.
    faces_.clear();
    if (++epoch_ == 0) {  // wrapped: old stamps could pass for new ones
      std::fill(mark_epoch_.begin(), mark_epoch_.end(), 0);
      epoch_ = 1;
    }
    if (mark_epoch_.size() < handles_.size()) {
      mark_epoch_.resize(handles_.size(), 0);
      mark_place_.resize(handles_.size(), 0);
    }
    const auto place = [&](int32_t i) {
      return mark_epoch_[i] == epoch_ ? mark_place_[i] : std::numeric_limits<uint32_t>::max();
    };
    for (uint32_t k = 0; k < vertices.size(); ++k) {
      const int32_t i = vertices[k];
      if (mark_epoch_[i] != epoch_) mark_epoch_[i] = epoch_, mark_place_[i] = k;
    }
    for (uint32_t k = 0; k < vertices.size(); ++k) {
      const int32_t i = vertices[k];
      if (place(i) != k) continue;  // listed before
      auto c = t_.incident_faces(handles_[i]), done = c;
      if (c == nullptr) continue;
      do {
        const Face_handle h = c;
        bool first = true;
        for (int j = 0; j < 3 && first; ++j) {
          const Vertex_handle v = h->vertex(j);
          if constexpr (std::is_same_v<T, ConstrainedDelaunay>) {
            if (t_.is_infinite(v)) continue;
          }
          first = place(v->info()) >= k;
        }
        if (first) faces_.push_back(h);
      } while (++c != done);
    }
    MeshFace face;
    for (const Face_handle h : faces_) {
      if (Face(packing, h, &face)) f(face);
    }
  }

 protected:
  // The faces a removal of v makes have only v's neighbours as vertices: their positions.
  void TouchNeighbours(const Packing& packing, Vertex_handle v) {
    const auto touch = [&](auto c) {
      const auto done = c;
      if (c == nullptr) return;
      do {
        if (!t_.is_infinite(c)) touched_[c->info()] = 1;
      } while (++c != done);
    };
    if constexpr (std::is_same_v<T, ConstrainedDelaunay>) {
      touch(t_.incident_vertices(v));
    } else {
      touch(t_.adjacent_vertices(v));
    }
  }

  // A face near p for CGAL's walk to start from, the one of the nearest vertex (other than
  // `skip`) within 2 r: from an arbitrary face, every locate and insert walked O(sqrt N) faces,
  // most of a 10^6-disk tuning's time. The walk's start changes its cost, never its result.
  Face_handle StartNear(const Packing& packing, Point2 p, int32_t skip = -1) const {
    int32_t nearest = -1;
    double nearest_d2 = std::numeric_limits<double>::infinity();
    packing.ForEachWithin(p, 2 * packing.max_radius(), [&](int32_t j, Vector2 d) {
      if (j == skip || static_cast<size_t>(j) >= handles_.size()) return;
      if (const double d2 = SquaredLength(d); d2 < nearest_d2) {
        nearest = j;
        nearest_d2 = d2;
      }
    });
    return nearest >= 0 ? handles_[nearest]->face() : Face_handle();
  }

  // Every centre, in spatial order, each from the face of the last one.
  absl::Status InsertAll(const Packing& packing, const RunControl& control) {
    handles_.resize(packing.size());
    touched_.assign(packing.size(), 0);
    Face_handle hint;
    int64_t count = 0;
    for (const int32_t i : SortedOrder(packing)) {
      if (control.ShouldStopAt(++count)) return control.StopStatus();
      const Point2 p = packing.center(i);
      const size_t before = t_.number_of_vertices();
      const Vertex_handle v = t_.insert(typename T::Point(p.x, p.y), hint);
      if (t_.number_of_vertices() == before) return CoincidentError();
      v->info() = i;
      handles_[i] = v;
      hint = v->face();
    }
    return absl::OkStatus();
  }

  // The face as a MeshFace; false when it is not a face of the mesh (infinite, outside D).
  virtual bool Face(const Packing& packing, Face_handle h, MeshFace* out) const = 0;

  T t_;
  std::vector<Vertex_handle> handles_;  // by disk index
  mutable std::vector<Face_handle> faces_;
  // ForEachFaceAround's marks, by disk index.
  mutable std::vector<uint32_t> mark_epoch_, mark_place_;
  mutable uint32_t epoch_ = 0;
  // A flag a disk, which follows its disk as handles_ does: a bounded log (a list of positions
  // grew by tens of points a repair, 100 MB and more in a pass over 10^6 disks).
  std::vector<uint8_t> touched_;
};

class PeriodicImpl final : public TriangulationImpl<PeriodicDelaunay> {
 public:
  explicit PeriodicImpl(double side) {
    t_ = PeriodicDelaunay(PeriodicTraits::Iso_rectangle_2(0, 0, side, side));
  }

  absl::Status Build(const Packing& packing, const RunControl& control) {
    if (absl::Status s = InsertAll(packing, control); !s.ok()) return s;
    if (!t_.is_1_cover()) {
      return absl::FailedPreconditionError(absl::StrCat(
          "the ", packing.size(),
          " disks are too few or too sparse for a periodic Delaunay triangulation of the torus; "
          "use a maximal packing"));
    }
    return absl::OkStatus();
  }

  bool CanPlace(const Packing& packing, Point2 p) const override {
    PeriodicDelaunay::Locate_type lt;
    int li;
    t_.locate(PeriodicDelaunay::Point(p.x, p.y), lt, li, StartNear(packing, p));
    return lt != PeriodicDelaunay::VERTEX;
  }
  bool valid() const override { return t_.is_1_cover(); }

  void ForEachFace(const Packing& packing,
                   absl::FunctionRef<void(const MeshFace&)> f) const override {
    MeshFace face;
    for (auto h = t_.faces_begin(); h != t_.faces_end(); ++h) {
      if (Face(packing, h, &face)) f(face);
    }
  }

 private:
  bool Face(const Packing&, Face_handle h, MeshFace* out) const override {
    const auto tri = t_.triangle(h);
    for (int k = 0; k < 3; ++k) {
      out->vertex[k] = h->vertex(k)->info();
      out->corner[k] = {tri.vertex(k).x(), tri.vertex(k).y()};
    }
    return true;
  }
};

class ConstrainedImpl final : public TriangulationImpl<ConstrainedDelaunay> {
 public:
  absl::Status Build(const Packing& packing, const RunControl& control) {
    if (absl::Status s = InsertAll(packing, control); !s.ok()) return s;
    for (const auto& [a, b] : BoundarySubsegmentDisks(packing)) {
      t_.insert_constraint(handles_[a], handles_[b]);
    }
    if (t_.number_of_vertices() != static_cast<size_t>(packing.size())) {
      return absl::FailedPreconditionError(
          "the boundary sub-segments between pinned disks cross each other (a radius too large "
          "for the polygon's features); use a smaller radius");
    }
    return absl::OkStatus();
  }

  bool CanPlace(const Packing& packing, Point2 p) const override {
    ConstrainedDelaunay::Locate_type lt;
    int li;
    const Face_handle f =
        t_.locate(ConstrainedDelaunay::Point(p.x, p.y), lt, li, StartNear(packing, p));
    if (lt == ConstrainedDelaunay::VERTEX) return false;
    return !(lt == ConstrainedDelaunay::EDGE && t_.is_constrained({f, li}));
  }
  bool valid() const override { return true; }

  void ForEachFace(const Packing& packing,
                   absl::FunctionRef<void(const MeshFace&)> f) const override {
    MeshFace face;
    for (const Face_handle h : t_.finite_face_handles()) {
      if (Face(packing, h, &face)) f(face);
    }
  }

 private:
  // The faces inside D: as DelaunayMesh keeps them for a conforming packing (inside the boundary
  // chain), judged here by the centroid, which agrees away from chords that cut off a skipped
  // polygon vertex.
  bool Face(const Packing& packing, Face_handle h, MeshFace* out) const override {
    if (t_.is_infinite(h)) return false;
    for (int k = 0; k < 3; ++k) {
      const auto& p = h->vertex(k)->point();
      out->vertex[k] = h->vertex(k)->info();
      out->corner[k] = {p.x(), p.y()};
    }
    const Point2 centroid{(out->corner[0].x + out->corner[1].x + out->corner[2].x) / 3,
                          (out->corner[0].y + out->corner[1].y + out->corner[2].y) / 3};
    return packing.domain().Contains(centroid);
  }
};

}  // namespace

absl::StatusOr<LiveTriangulation> LiveTriangulation::Build(const Packing& packing,
                                                           const RunControl& control) {
  try {
    if (packing.domain().periodic()) {
      auto impl = std::make_unique<PeriodicImpl>(packing.domain().side());
      if (absl::Status s = impl->Build(packing, control); !s.ok()) return s;
      return LiveTriangulation(std::move(impl));
    }
    if (packing.pinned_count() == 0) {
      return absl::FailedPreconditionError(
          "non-obtuse tuning of a polygon needs a boundary-conforming session (create it with "
          "conform_boundary, CLI --conform-boundary): without pinned boundary disks its mesh has "
          "no boundary edges, and triangles reaching across the boundary cannot be judged");
    }
    auto impl = std::make_unique<ConstrainedImpl>();
    if (absl::Status s = impl->Build(packing, control); !s.ok()) return s;
    return LiveTriangulation(std::move(impl));
  } catch (const std::bad_alloc&) {
    return absl::ResourceExhaustedError(
        "out of memory while triangulating the packing; tune a smaller packing");
  } catch (const std::exception& e) {
    return absl::InternalError(
        absl::StrCat("CGAL failed while triangulating the packing: ", e.what()));
  }
}

LiveTriangulation::LiveTriangulation(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
LiveTriangulation::LiveTriangulation(LiveTriangulation&&) noexcept = default;
LiveTriangulation& LiveTriangulation::operator=(LiveTriangulation&&) noexcept = default;
LiveTriangulation::~LiveTriangulation() = default;

bool LiveTriangulation::CanPlace(const Packing& packing, Point2 p) const {
  return impl_->CanPlace(packing, p);
}
bool LiveTriangulation::Mobile(int32_t i) const { return impl_->Mobile(i); }
bool LiveTriangulation::valid() const { return impl_->valid(); }
void LiveTriangulation::Added(const Packing& packing, int32_t i) { impl_->Added(packing, i); }
void LiveTriangulation::Moved(const Packing& packing, int32_t i) { impl_->Moved(packing, i); }
void LiveTriangulation::Removing(const Packing& packing, int32_t i) { impl_->Removing(packing, i); }
void LiveTriangulation::ForEachFaceAround(const Packing& packing, std::span<const int32_t> vertices,
                                          absl::FunctionRef<void(const MeshFace&)> f) const {
  impl_->ForEachFaceAround(packing, vertices, f);
}
std::vector<int32_t> LiveTriangulation::TakeTouched() { return impl_->TakeTouched(); }
void LiveTriangulation::ForEachFace(const Packing& packing,
                                    absl::FunctionRef<void(const MeshFace&)> f) const {
  impl_->ForEachFace(packing, f);
}

}  // namespace disktune

#include "server/engine/mesh/delaunay_mesh.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Spatial_sort_traits_adapter_2.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <CGAL/property_map.h>
#include <CGAL/spatial_sort.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <new>
#include <numeric>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "server/engine/base/exception_status.h"
#include "server/engine/base/status_macros.h"
#include "server/engine/geometry/cgal_triangulations.h"
#include "server/engine/sampling/boundary_sampling.h"

namespace disktune {
namespace {

using cgal::Kernel;
using cgal::PeriodicDelaunay;
using cgal::PeriodicTraits;

// A vertex of the ghost-band triangulation: disk `index` translated by `offset` periods.
struct Site {
  int32_t index = -1;
  PeriodOffset offset;
};
bool SiteLess(const Site& a, const Site& b) {
  return std::tie(a.index, a.offset.x, a.offset.y) < std::tie(b.index, b.offset.x, b.offset.y);
}

using SiteVb = CGAL::Triangulation_vertex_base_with_info_2<Site, Kernel>;
using SiteTds = CGAL::Triangulation_data_structure_2<SiteVb>;
using Delaunay = CGAL::Delaunay_triangulation_2<Kernel, SiteTds>;
// Boundary-conforming packings: the boundary sub-segments are constraints. Exact_predicates_tag
// tolerates a centre on a constraint (it splits there); a crossing would add a vertex with the
// default info (index -1), which is reported.
// Face info: the nesting level in the constraints (-1 until marked); odd levels are inside D.
using ConstrainedFb =
    CGAL::Triangulation_face_base_with_info_2<int, Kernel,
                                              CGAL::Constrained_triangulation_face_base_2<Kernel>>;
using ConstrainedTds = CGAL::Triangulation_data_structure_2<SiteVb, ConstrainedFb>;
using ConstrainedDelaunay =
    CGAL::Constrained_Delaunay_triangulation_2<Kernel, ConstrainedTds, CGAL::Exact_predicates_tag>;

// The first ghost band is this many largest radii wide: a maximal packing's Delaunay circles
// have radius <= r_max, so their triangles need copies within 2 r_max of the square.
constexpr double kBandWidthInRadii = 2.5;
// Wider bands than this many periods are not tried: such packings have a handful of disks.
constexpr double kMaxBandInPeriods = 2;

using SitePoint = std::pair<Kernel::Point_2, Site>;

// Inserts the sites in a spatially sorted order, each from the face of the last one. Sorting
// the pairs themselves (CGAL's insert_with_info sorts indices) keeps the walk cache-friendly.
template <typename Triangulation>
void InsertSorted(std::vector<SitePoint>* sites, Triangulation* t) {
  using SortTraits =
      CGAL::Spatial_sort_traits_adapter_2<Kernel, CGAL::First_of_pair_property_map<SitePoint>>;
  CGAL::spatial_sort(sites->begin(), sites->end(), SortTraits());
  typename Triangulation::Face_handle hint;
  for (const SitePoint& s : *sites) {
    const typename Triangulation::Vertex_handle v = t->insert(s.first, hint);
    v->info() = s.second;
    hint = v->face();
  }
}

absl::Status CoincidentCentresError(const Packing& packing) {
  std::vector<int32_t> order(packing.size());
  std::iota(order.begin(), order.end(), 0);
  const auto key = [&](int32_t i) {
    return std::make_pair(packing.center(i).x, packing.center(i).y);
  };
  std::sort(order.begin(), order.end(), [&](int32_t a, int32_t b) { return key(a) < key(b); });
  for (size_t k = 1; k < order.size(); ++k) {
    if (key(order[k - 1]) == key(order[k])) {
      return absl::InvalidArgumentError(absl::StrCat(
          "disks ", std::min(order[k - 1], order[k]), " and ", std::max(order[k - 1], order[k]),
          " have the same centre; a Delaunay mesh needs distinct centres"));
    }
  }
  return absl::InvalidArgumentError(
      "two disks have the same centre; a mesh needs distinct centres");
}

// Appends the triangle (a, b, c) (counter-clockwise) rotated so that its lexicographically
// smallest site comes first, with offsets relative to that site, if that site has offset (0, 0).
// Returns whether it was kept.
bool KeepCanonical(const Site (&s)[3], TriangleMesh* mesh) {
  int k = 0;
  if (SiteLess(s[1], s[k])) k = 1;
  if (SiteLess(s[2], s[k])) k = 2;
  if (!(s[k].offset == PeriodOffset{})) return false;
  std::array<int32_t, 3> tri;
  std::array<PeriodOffset, 3> off;
  for (int j = 0; j < 3; ++j) {
    const Site& v = s[(k + j) % 3];
    tri[j] = v.index;
    off[j] = v.offset;
  }
  mesh->triangles.push_back(tri);
  mesh->offsets.push_back(off);
  return true;
}

double SquaredCircumradius(Point2 a, Point2 b, Point2 c) {
  const Vector2 u = b - a, v = c - a;
  const double d = 2 * Cross(u, v);
  if (d == 0) return std::numeric_limits<double>::infinity();
  const double uu = SquaredLength(u), vv = SquaredLength(v);
  const Vector2 center{(v.y * uu - u.y * vv) / d, (u.x * vv - v.x * uu) / d};
  return SquaredLength(center);
}

enum class BandResult { kDone, kWiden, kDegenerate };

// One attempt with a ghost band `band` wide. kWiden: some kept circle reaches beyond the band,
// or triangles are missing (*wanted_band says how wide a band would hold the circles seen).
// kDegenerate: a kept triangle has a cocircular neighbour, so copies may disagree.
absl::StatusOr<BandResult> TorusByGhostBand(const Packing& packing, double band,
                                            const RunControl& control, TriangleMesh* mesh,
                                            double* wanted_band) {
  const int64_t n = packing.size();
  const double side = packing.domain().side();
  const int k = static_cast<int>(std::ceil(band / side));
  std::vector<SitePoint> sites;
  sites.reserve(band < side ? n + n / 4 + 64 : (2 * k + 1) * (2 * k + 1) * n);
  for (int32_t i = 0; i < n; ++i) {
    const Point2 p = packing.center(i);
    for (int oy = -k; oy <= k; ++oy) {
      const double y = p.y + oy * side;
      if (y < -band || y > side + band) continue;
      for (int ox = -k; ox <= k; ++ox) {
        const double x = p.x + ox * side;
        if (x < -band || x > side + band) continue;
        sites.push_back(
            {Kernel::Point_2(x, y), Site{i, {static_cast<int8_t>(ox), static_cast<int8_t>(oy)}}});
      }
    }
  }
  if (control.ShouldStop()) return control.StopStatus();
  Delaunay t;
  InsertSorted(&sites, &t);
  if (t.number_of_vertices() != sites.size()) return CoincidentCentresError(packing);
  sites = {};
  if (control.ShouldStop()) return control.StopStatus();
  control.Report({"meshing", n, 0.6});

  mesh->triangles.clear();
  mesh->offsets.clear();
  mesh->triangles.reserve(2 * n);
  mesh->offsets.reserve(2 * n);
  double max_r2 = 0;
  bool degenerate = false;
  int64_t count = 0;
  if (t.dimension() == 2) {
    for (const auto f : t.finite_face_handles()) {
      if (control.ShouldStopAt(++count)) return control.StopStatus();
      const Site s[3] = {f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()};
      if (!KeepCanonical(s, mesh)) continue;
      const auto& p0 = f->vertex(0)->point();
      const auto& p1 = f->vertex(1)->point();
      const auto& p2 = f->vertex(2)->point();
      max_r2 = std::max(max_r2,
                        SquaredCircumradius({p0.x(), p0.y()}, {p1.x(), p1.y()}, {p2.x(), p2.y()}));
      for (int e = 0; e < 3 && !degenerate; ++e) {
        const auto g = f->neighbor(e);
        if (t.is_infinite(g)) continue;
        const auto& q = g->vertex(g->index(f))->point();
        degenerate = t.side_of_oriented_circle(f, q) == CGAL::ON_ORIENTED_BOUNDARY;
      }
    }
  }
  // Every point of a kept circle lies within 2R of its first vertex, which is in the square.
  const double reach = 2 * std::sqrt(max_r2);
  *wanted_band = std::max(2 * band, 1.05 * reach);
  if (!(reach < band * (1 - kEps)) || mesh->triangle_count() != 2 * n) {
    // Too narrow a band can only lose true triangles or keep false ones whose circle leaves it.
    return degenerate && reach < band * (1 - kEps) ? BandResult::kDegenerate : BandResult::kWiden;
  }
  return degenerate ? BandResult::kDegenerate : BandResult::kDone;
}

// CGAL's periodic triangulation, whose symbolic perturbation keeps cocircular cases consistent.
absl::Status TorusByPeriodicTriangulation(const Packing& packing, const RunControl& control,
                                          TriangleMesh* mesh) {
  const int64_t n = packing.size();
  const double side = packing.domain().side();
  PeriodicDelaunay t(PeriodicTraits::Iso_rectangle_2(0, 0, side, side));
  PeriodicDelaunay::Face_handle hint;
  for (int32_t i = 0; i < n; ++i) {
    if (control.ShouldStopAt(i)) return control.StopStatus();
    const Point2 p = packing.center(i);
    const size_t before = t.number_of_vertices();
    const auto v = t.insert(PeriodicDelaunay::Point(p.x, p.y), hint);
    if (t.number_of_vertices() == before) return CoincidentCentresError(packing);
    v->info() = i;
    hint = v->face();
  }
  if (t.number_of_vertices() != static_cast<size_t>(n)) return CoincidentCentresError(packing);
  if (!t.is_1_cover()) {
    return absl::FailedPreconditionError(absl::StrCat(
        "the ", n, " disks are too few or too sparse for a periodic Delaunay triangulation of the ",
        "torus (some empty circle spans a quarter of the period); use a maximal packing"));
  }
  if (control.ShouldStop()) return control.StopStatus();
  mesh->triangles.clear();
  mesh->offsets.clear();
  for (auto f = t.faces_begin(); f != t.faces_end(); ++f) {
    Site s[3];
    for (int j = 0; j < 3; ++j) {
      const auto o = t.get_offset(f, j);
      s[j] = {f->vertex(j)->info(), {static_cast<int8_t>(o.x()), static_cast<int8_t>(o.y())}};
    }
    // Re-base the copy on its smallest site, then keep it (it is the only copy).
    int k = 0;
    if (SiteLess(s[1], s[k])) k = 1;
    if (SiteLess(s[2], s[k])) k = 2;
    const PeriodOffset base = s[k].offset;
    for (Site& v : s) {
      v.offset = {static_cast<int8_t>(v.offset.x - base.x),
                  static_cast<int8_t>(v.offset.y - base.y)};
    }
    KeepCanonical(s, mesh);
  }
  if (mesh->triangle_count() != 2 * n) {
    return absl::InternalError(absl::StrCat("the periodic triangulation of ", n, " disks has ",
                                            mesh->triangle_count(),
                                            " triangles instead of 2N; this is a bug"));
  }
  return absl::OkStatus();
}

absl::Status TorusMesh(const Packing& packing, const RunControl& control, TriangleMesh* mesh) {
  const double side = packing.domain().side();
  mesh->period = side;
  if (packing.empty()) return absl::OkStatus();
  double band = std::min(kBandWidthInRadii * packing.max_radius(), kMaxBandInPeriods * side);
  for (;;) {
    double wanted = 0;
    ASSIGN_OR_RETURN(const BandResult result,
                     TorusByGhostBand(packing, band, control, mesh, &wanted));
    if (result == BandResult::kDone) return absl::OkStatus();
    if (result == BandResult::kDegenerate || band >= kMaxBandInPeriods * side) break;
    band = std::min(wanted, kMaxBandInPeriods * side);
  }
  return TorusByPeriodicTriangulation(packing, control, mesh);
}

// The boundary sub-segments of a conforming packing as constraints, between the vertices of its
// pinned disks.
absl::Status InsertBoundaryConstraints(const Packing& packing, ConstrainedDelaunay* t) {
  std::vector<ConstrainedDelaunay::Vertex_handle> vertex(packing.size());
  for (const auto v : t->finite_vertex_handles()) vertex[v->info().index] = v;
  for (const auto& [i, j] : BoundarySubsegmentDisks(packing)) {
    t->insert_constraint(vertex[i], vertex[j]);
  }
  if (t->number_of_vertices() != static_cast<size_t>(packing.size())) {
    return absl::FailedPreconditionError(
        "the boundary sub-segments between pinned disks cross each other (a radius too large "
        "for the polygon's features); use a smaller radius");
  }
  return absl::OkStatus();
}

// Marks every face of `t` with its nesting level in the constraints: 0 for the faces reachable
// from the infinite face without crossing a constraint, +1 for each constraint crossed. Exact,
// unlike a centroid test, for slivers between nearly collinear boundary points.
void MarkNestingLevels(ConstrainedDelaunay* t) {
  for (const auto f : t->all_face_handles()) f->info() = -1;
  std::vector<ConstrainedDelaunay::Edge> border;
  std::vector<ConstrainedDelaunay::Face_handle> queue;
  const auto flood = [&](ConstrainedDelaunay::Face_handle start, int level) {
    if (start->info() != -1) return;
    queue.assign(1, start);
    while (!queue.empty()) {
      const ConstrainedDelaunay::Face_handle f = queue.back();
      queue.pop_back();
      if (f->info() != -1) continue;
      f->info() = level;
      for (int i = 0; i < 3; ++i) {
        const ConstrainedDelaunay::Face_handle n = f->neighbor(i);
        if (n->info() != -1) continue;
        if (t->is_constrained({f, i})) {
          border.push_back({f, i});
        } else {
          queue.push_back(n);
        }
      }
    }
  };
  flood(t->infinite_face(), 0);
  for (size_t k = 0; k < border.size(); ++k) {  // border grows while flooding
    const ConstrainedDelaunay::Edge e = border[k];
    const ConstrainedDelaunay::Face_handle n = e.first->neighbor(e.second);
    flood(n, e.first->info() + 1);
  }
}

// Plain Delaunay, or constrained Delaunay with the boundary sub-segments for packings with pinned
// disks (a plain Delaunay edge between consecutive pinned points can be missing where other
// parts of D come close: thin gaps, across a hole, at sharp corners).
template <typename Triangulation>
absl::Status PolygonMeshWith(const Packing& packing, const RunControl& control,
                             TriangleMesh* mesh) {
  const int64_t n = packing.size();
  std::vector<SitePoint> sites;
  sites.reserve(n);
  for (int32_t i = 0; i < n; ++i) {
    const Point2 p = packing.center(i);
    sites.push_back({Kernel::Point_2(p.x, p.y), Site{i, {}}});
  }
  Triangulation t;
  InsertSorted(&sites, &t);
  if (t.number_of_vertices() != sites.size()) return CoincidentCentresError(packing);
  constexpr bool kConstrained = std::is_same_v<Triangulation, ConstrainedDelaunay>;
  if constexpr (kConstrained) {
    RETURN_IF_ERROR(InsertBoundaryConstraints(packing, &t));
    MarkNestingLevels(&t);
  }
  if (control.ShouldStop()) return control.StopStatus();
  control.Report({"meshing", n, 0.6});
  if (t.dimension() < 2) return absl::OkStatus();
  const Domain& domain = packing.domain();
  mesh->triangles.reserve(2 * n);
  int64_t count = 0;
  for (const auto f : t.finite_face_handles()) {
    if (control.ShouldStopAt(++count)) return control.StopStatus();
    if constexpr (kConstrained) {
      if (f->info() % 2 == 0) continue;  // outside the boundary chain
    } else {
      const auto& a = f->vertex(0)->point();
      const auto& b = f->vertex(1)->point();
      const auto& c = f->vertex(2)->point();
      const Point2 centroid{(a.x() + b.x() + c.x()) / 3, (a.y() + b.y() + c.y()) / 3};
      if (!domain.Contains(centroid)) continue;
    }
    mesh->triangles.push_back(
        {f->vertex(0)->info().index, f->vertex(1)->info().index, f->vertex(2)->info().index});
  }
  return absl::OkStatus();
}

absl::Status PolygonMesh(const Packing& packing, const RunControl& control, TriangleMesh* mesh) {
  if (packing.pinned_count() > 0) {
    return PolygonMeshWith<ConstrainedDelaunay>(packing, control, mesh);
  }
  return PolygonMeshWith<Delaunay>(packing, control, mesh);
}

absl::StatusOr<TriangleMesh> Mesh(const Packing& packing, const RunControl& control) {
  const int64_t n = packing.size();
  for (int32_t i = 0; i < n; ++i) {
    const Point2 p = packing.center(i);
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
      return absl::InvalidArgumentError(
          absl::StrCat("disk ", i, " has a non-finite centre; every centre must be finite"));
    }
  }
  control.Report({"meshing", n, 0});
  if (control.ShouldStop()) return control.StopStatus();
  TriangleMesh mesh;
  mesh.vertices = packing.centers();
  if (packing.domain().periodic()) {
    RETURN_IF_ERROR(TorusMesh(packing, control, &mesh));
  } else {
    RETURN_IF_ERROR(PolygonMesh(packing, control, &mesh));
  }
  control.Report({"meshing", n, 1});
  return mesh;
}

}  // namespace

absl::StatusOr<TriangleMesh> DelaunayMesh(const Packing& packing, const RunControl& control) {
  return StatusOfThrowing("meshing the packing", "mesh a smaller packing",
                          [&] { return Mesh(packing, control); });
}

}  // namespace disktune

#include <algorithm>
#include <cmath>
#include <functional>
#include <iterator>
#include <limits>
#include <new>
#include <numbers>
#include <optional>
#include <span>
#include <utility>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "server/engine/base/random.h"
#include "server/engine/base/status_macros.h"
#include "server/engine/domain/surface_sizing.h"
#include "server/engine/geometry/obtuse.h"
#include "server/engine/geometry/point_grid3.h"
#include "server/engine/geometry/tolerance.h"
#include "server/engine/mesh/restricted_delaunay_mesh.h"
#include "server/engine/nonobtuse/non_obtuse_passes.h"
#include "server/engine/nonobtuse/obtuse_repair.h"
#include "server/engine/nonobtuse/surface_density_tuner.h"
#include "server/engine/nonobtuse/surface_non_obtuse_tuner.h"
#include "server/engine/packing/restricted_voronoi.h"

namespace disktune {
namespace {

// The faces a change alters, and the points it may uncover, lie on the input triangles within
// kFaceReach r of a changed position (old or new): a maximal packing's triple points are within
// r (1 + kEps) of their three centres, a new centre removes a face only by coming nearer to its
// triple point than they are, and a point uncovered by a removal or a move was within
// r (1 + kEps) of the old position. So the restricted Voronoi cells are recomputed there only.
constexpr double kFaceReach = 1.1;
// The faces across an edge of a changed face have their triple points within 3 r of the change:
// the edge-manifold check looks that far (cells are not recomputed there, the live ones serve).
constexpr double kManifoldReach = 3.2;
// How far past the opposite edge's sphere a relocation pushes the obtuse vertex, as fractions of
// its radius (as the planar repair).
constexpr double kPushes[] = {0.02, 0.08, 0.2};
// Random relocations: offsets up to this times r around the centre, this many per unit effort.
constexpr double kJiggle = 0.35;
constexpr int kRelocationSamples = 6;
// Neighbour attraction in an ejection: the neighbours move this share of the way to the ejected
// centre (the first strength that is kept wins).
constexpr double kAttract[] = {0.25, 0.45};
// The thin-part rule (CellPieces) may apply where S is two sheets close together or folds back
// on itself: near a triangle that faces away (normals more than 90 degrees apart) from a triangle
// within kFaceReach r of it, a centre's cell reaching no farther on a maximal packing. The cells of
// the triangles within kThinZone r of such a triangle are kept, so that the pieces of every centre
// near it can be judged (a centre's cells lie on the triangles within 2 r of it).
constexpr double kThinZone = 4.4;
// At most this many disks hold a triple point in an injection (a maximal packing has about 3).
constexpr size_t kMaxHolders = 8;
// An injection or a resampling that needs more new disks than this is undone.
constexpr int kMaxNewDisks = 32;
// Void-diameter ejection: draws of the new centre before giving up (as the planar phase).
constexpr int kSiftSamples = 24;
// Local resampling: from this effort on, this many draws times the effort, over the disks within
// a reach of the triple point growing from 1.2 to 3 r over the draws, at most kResamplingDisks.
constexpr int kResamplingFromEffort = 2;
constexpr int kResamplingTries = 6;
constexpr size_t kResamplingDisks = 24;

// A hashed grid of ids that may be removed (PointGrid3 only grows), on PointGrid3's cells: the
// live centres, or the input triangles by their boxes.
class IdGrid {
 public:
  explicit IdGrid(double side) : inverse_side_(1 / side) {}
  void Insert(int32_t id, Point3 p) { cells_[GridCell3Of(p, inverse_side_)].push_back(id); }
  void InsertBox(int32_t id, const Box3& box) {
    ForEachGridCell3(GridCell3Of(box.lo, inverse_side_), GridCell3Of(box.hi, inverse_side_),
                     [&](const GridCell3& cell) { cells_[cell].push_back(id); });
  }
  void Remove(int32_t id, Point3 p) {
    const auto it = cells_.find(GridCell3Of(p, inverse_side_));
    if (it == cells_.end()) return;
    std::vector<int32_t>& ids = it->second;
    const auto at = std::find(ids.begin(), ids.end(), id);
    if (at != ids.end()) {
      *at = ids.back();
      ids.pop_back();
    }
    if (ids.empty()) cells_.erase(it);
  }
  // visit(id) for every id in a cell meeting the cube [p - radius, p + radius] (an id inserted
  // by its box may be visited more than once).
  template <typename Visit>
  void ForEachNear(Point3 p, double radius, Visit&& visit) const {
    ForEachGridCell3Near(p, radius, inverse_side_, [&](const GridCell3& cell) {
      const auto it = cells_.find(cell);
      if (it == cells_.end()) return;
      for (const int32_t id : it->second) visit(id);
    });
  }

 private:
  double inverse_side_;
  absl::flat_hash_map<GridCell3, std::vector<int32_t>> cells_;
};

// A side for the triangle grid: r, or larger when the triangles are so much larger than r that
// their boxes would fill too many cells.
double TriangleGridSide(const SurfaceMesh& mesh, double r) {
  const double limit = 16.0 * static_cast<double>(mesh.triangle_count()) + 1e6;
  double side = r;
  for (int round = 0; round < 40; ++round) {
    double cells = 0;
    for (int64_t t = 0; t < mesh.triangle_count(); ++t) {
      const Box3 b = mesh.triangle(t).Bounds();
      cells += (std::floor((b.hi.x - b.lo.x) / side) + 2) *
               (std::floor((b.hi.y - b.lo.y) / side) + 2) *
               (std::floor((b.hi.z - b.lo.z) / side) + 2);
      if (cells > limit) break;
    }
    if (cells <= limit) break;
    side *= 2;
  }
  return side;
}

// A face of the live mesh: a restricted Delaunay triangle, found at its triple point.
struct Face {
  MeshTriangle key;       // sorted
  MeshTriangle oriented;  // as the input triangle's normal
  Point3 x;               // the triple point (a restricted Voronoi vertex)
  int32_t triangle = 0;   // the input triangle it lies on
  int obtuse = -1;        // the index in `oriented` of the obtuse corner, or -1
  double max_deg = 0;
  double min_deg = 0;
};

struct Target {
  int32_t vertex = -1;
  Point3 position;
};

void AddToTally(const Face& f, ObtuseTally* tally) {
  tally->max_deg = std::max(tally->max_deg, f.max_deg);
  tally->min_deg = std::min(tally->min_deg, f.min_deg);
  if (f.obtuse >= 0) {
    ++tally->count;
    tally->excess_deg += f.max_deg - 90;
  }
}

// A surface packing being tuned and its live restricted Delaunay mesh, with the local operations
// both surface tuners share (each logged, to keep or undo as a whole).
//
// Variable sizing (a SurfaceSizing given): disk i has its own radius r_i = r(p_i), set from the
// sizing wherever a centre is put or moved; r is then R, the sizing's largest radius, the scale of
// every reach (grids, the triangles near a change, the neighbour lists). The rules are the
// surface verifier's (guide section 2): a centre may be put at x when no other disk holds it
// (|x - p_j| >= r_j, which keeps |p_i - p_j| >= min(r_i, r_j)); the cells are those of the
// restricted power diagram (radical planes instead of bisector planes, as RestrictedVoronoi) and
// a cell is covered when its vertices are within r_i (1 + kEps) of its centre (the power function,
// convex on the cell, peaks at a vertex); the mesh is their dual, as GetMesh builds it.
struct SurfaceLive {
  SurfaceMesh mesh;
  double r = 0;
  bool closed = false;
  // Variable sizing: the sizing, each centre's radius (by id, as pos) and the sum of their
  // squares over the live centres.
  bool variable = false;
  std::optional<SurfaceSizing> sizing;
  std::vector<double> rad;
  double square_sum = 0;
  double square_sum_before = 0;  // before the operation under way
  // Centres by stable id; a removed one stays as a tombstone (alive 0) until packing().
  std::vector<Point3> pos;
  std::vector<int32_t> tri;
  std::vector<uint8_t> alive;
  int64_t alive_count = 0;
  IdGrid centres;
  IdGrid triangles;
  // The live mesh: the faces found on each input triangle.
  std::vector<std::vector<Face>> faces;
  TuningRng rng;
  // The thin-part rule as the restricted Delaunay mesh applies it (CellPieces): the centres left
  // out of each input triangle (their pieces there are not connected to their own), the triangles
  // where it may apply (`zone`, see kThinBall) and their cells, kept to judge the pieces of the
  // centres near them.
  struct StoredCell {
    int32_t i;
    std::vector<CellVertex> cell;
  };
  std::vector<std::vector<int32_t>> left_out;
  std::vector<uint8_t> zone;
  bool any_zone = false;
  std::vector<std::vector<StoredCell>> cells;
  CellPieces pieces;
  // Evaluate keeps the cells of every recomputed triangle (void-diameter ejection reads them).
  bool want_cells = false;

  // The changes of the operation under way, to undo.
  enum class Change { kMoved, kAdded, kRemoved };
  struct Logged {
    Change change;
    int32_t id;
    Point3 pos;
    int32_t tri;
    double rad = 0;  // variable sizing: the radius before
  };
  std::vector<Logged> log;

  // Scratch.
  std::vector<uint32_t> seen, taken;
  uint32_t seen_stamp = 0, taken_stamp = 0;
  absl::flat_hash_map<int32_t, std::vector<int32_t>> neighbour_cache;
  std::vector<std::pair<double, int32_t>> near;
  std::vector<int32_t> candidates;
  std::vector<CellVertex> cell, clipped;
  std::vector<uint32_t> eval_stamp_of;
  std::vector<int32_t> eval_slot;
  uint32_t eval_stamp = 0;

  // The result of recomputing the cells of the triangles near the change.
  struct Evaluation {
    std::vector<int32_t> tris;  // sorted
    std::vector<std::vector<Face>> after;
    std::vector<std::vector<StoredCell>> after_cells;  // on zone triangles
    // The triangles whose left-out centres change, with their new lists (thin parts only).
    std::vector<std::pair<int32_t, std::vector<int32_t>>> left_out;
    bool extended = false;  // tris holds triangles the thin-part rule recomputed
    bool covered = true;
    double gap2 = 0;
    Point3 far;
    int32_t far_tri = -1;
  } eval;

  // `variable_sizing` not null: variable sizing, `radius` its largest radius.
  SurfaceLive(SurfaceMesh m, double radius, uint64_t seed,
              const SurfaceSizing* variable_sizing = nullptr)
      : mesh(std::move(m)),
        r(radius),
        closed(mesh.boundary_edge_count() == 0),
        variable(variable_sizing != nullptr),
        centres(radius),
        triangles(TriangleGridSide(mesh, radius)),
        rng(seed),
        pieces(mesh) {
    if (variable_sizing != nullptr) sizing = *variable_sizing;
    const auto n = static_cast<size_t>(mesh.triangle_count());
    faces.resize(n);
    seen.assign(n, 0);
    taken.assign(n, 0);
    left_out.resize(n);
    cells.resize(n);
    eval_stamp_of.assign(n, 0);
    eval_slot.assign(n, -1);
    for (int64_t t = 0; t < mesh.triangle_count(); ++t) {
      triangles.InsertBox(static_cast<int32_t>(t), mesh.triangle(t).Bounds());
    }
    MarkThinParts();
  }

  // Marks the zone (see kThinZone): the triangles within kThinZone r of a triangle h that faces
  // away (normals more than 90 degrees apart) from a triangle within kFaceReach r of it.
  void MarkThinParts() {
    const auto n = static_cast<size_t>(mesh.triangle_count());
    std::vector<Vector3> normals(n);
    std::vector<double> sizes(n, 0);
    std::vector<Point3> middles(n);
    for (size_t h = 0; h < n; ++h) {
      const Triangle3 tr = mesh.triangle(static_cast<int64_t>(h));
      const Point3 m{(tr.a.x + tr.b.x + tr.c.x) / 3, (tr.a.y + tr.b.y + tr.c.y) / 3,
                     (tr.a.z + tr.b.z + tr.c.z) / 3};
      middles[h] = m;
      sizes[h] = std::sqrt(
          std::max({SquaredDistance(m, tr.a), SquaredDistance(m, tr.b), SquaredDistance(m, tr.c)}));
      normals[h] = Cross(tr.b - tr.a, tr.c - tr.a);
    }
    std::vector<int32_t> thin;
    for (size_t h = 0; h < n; ++h) {
      const Point3 m = middles[h];
      const double reach = kFaceReach * r + sizes[h];
      bool folded = false;
      triangles.ForEachNear(m, reach, [&](int32_t u) {
        const auto k = static_cast<size_t>(u);
        if (folded || Dot(normals[h], normals[k]) >= 0) return;
        const Point3 q = ClosestPointOnTriangle(m, mesh.triangle(u));
        folded = SquaredDistance(m, q) <= reach * reach;
      });
      if (folded) thin.push_back(static_cast<int32_t>(h));
    }
    zone.assign(n, 0);
    any_zone = !thin.empty();
    if (!any_zone) return;
    // The zone: within kThinZone r of a thin triangle along the surface (over centroids of
    // triangles across edges; the other sheet of a thin part is thin itself).
    std::vector<std::pair<uint64_t, int32_t>> sides;
    sides.reserve(3 * n);
    for (size_t t = 0; t < n; ++t) {
      const MeshTriangle& f = mesh.triangles()[t];
      for (int e = 0; e < 3; ++e) {
        const auto lo = static_cast<uint64_t>(std::min(f[e], f[(e + 1) % 3]));
        const auto hi = static_cast<uint64_t>(std::max(f[e], f[(e + 1) % 3]));
        sides.emplace_back((lo << 32) | hi, static_cast<int32_t>(t));
      }
    }
    std::sort(sides.begin(), sides.end());
    std::vector<std::vector<int32_t>> across(n);
    for (size_t k = 0; k + 1 < sides.size(); ++k) {
      if (sides[k].first != sides[k + 1].first) continue;
      across[static_cast<size_t>(sides[k].second)].push_back(sides[k + 1].second);
      across[static_cast<size_t>(sides[k + 1].second)].push_back(sides[k].second);
    }
    std::vector<double> along(n, std::numeric_limits<double>::infinity());
    std::vector<std::pair<double, int32_t>> heap;
    for (const int32_t h : thin) {
      // A thin triangle larger than r reaches farther: its size counts as a head start.
      along[static_cast<size_t>(h)] = -sizes[static_cast<size_t>(h)];
      heap.emplace_back(along[static_cast<size_t>(h)], h);
    }
    std::make_heap(heap.begin(), heap.end(), std::greater<>());
    const double limit = kThinZone * r;
    while (!heap.empty()) {
      std::pop_heap(heap.begin(), heap.end(), std::greater<>());
      const auto [d, t] = heap.back();
      heap.pop_back();
      const auto k = static_cast<size_t>(t);
      if (d > along[k]) continue;
      zone[k] = 1;
      for (const int32_t u : across[k]) {
        const auto j = static_cast<size_t>(u);
        const double next = std::max(d, 0.0) + Distance(middles[k], middles[j]);
        if (next > limit + sizes[j] || next >= along[j]) continue;
        along[j] = next;
        heap.emplace_back(next, u);
        std::push_heap(heap.begin(), heap.end(), std::greater<>());
      }
    }
  }

  // The centres left out of triangle t: eval's new list, else the live one.
  const std::vector<int32_t>& LeftOut(int32_t t) const {
    for (const auto& [u, list] : eval.left_out) {
      if (u == t) return list;
    }
    return left_out[static_cast<size_t>(t)];
  }
  void SetLeftOut(int32_t t, std::vector<int32_t> list) {
    std::sort(list.begin(), list.end());
    for (auto& [u, old] : eval.left_out) {
      if (u == t) {
        old = std::move(list);
        return;
      }
    }
    eval.left_out.emplace_back(t, std::move(list));
  }
  bool InEval(int32_t t) const { return eval_stamp_of[static_cast<size_t>(t)] == eval_stamp; }

  // Centre i's radius.
  double Rad(int32_t i) const { return variable ? rad[static_cast<size_t>(i)] : r; }
  // The radius of a disk put at x on input triangle t.
  double RadiusAt(int32_t t, Point3 x) const { return variable ? sizing->RadiusAt(t, x) : r; }

  // The input triangles within `reach` of one of `points`, each once, into *out.
  void TrianglesNear(std::span<const Point3> points, double reach, std::vector<int32_t>* out) {
    out->clear();
    if (++taken_stamp == 0) std::fill(taken.begin(), taken.end(), 0), taken_stamp = 1;
    const double reach2 = reach * reach;
    for (const Point3& p : points) {
      if (++seen_stamp == 0) std::fill(seen.begin(), seen.end(), 0), seen_stamp = 1;
      triangles.ForEachNear(p, reach, [&](int32_t t) {
        const auto k = static_cast<size_t>(t);
        if (seen[k] == seen_stamp || taken[k] == taken_stamp) return;
        seen[k] = seen_stamp;
        if (SquaredDistance(p, ClosestPointOnTriangle(p, mesh.triangle(t))) <= reach2) {
          taken[k] = taken_stamp;
          out->push_back(t);
        }
      });
    }
    std::sort(out->begin(), out->end());
  }

  // The nearest point of the input triangles within r of `target`, and its triangle.
  std::optional<std::pair<Point3, int32_t>> Project(Point3 target) const {
    double best = r * r;
    std::optional<std::pair<Point3, int32_t>> out;
    triangles.ForEachNear(target, r, [&](int32_t t) {
      const Point3 q = ClosestPointOnTriangle(target, mesh.triangle(t));
      const double d2 = SquaredDistance(q, target);
      if (d2 < best || (d2 == best && out.has_value() && t < out->second)) {
        best = d2;
        out = std::make_pair(q, t);
      }
    });
    return out;
  }

  // Whether a centre (`moving`, or a new one: -1) may be put at x: no other live centre within r.
  // Variable sizing: no other live disk holds x (|x - p_j| >= r_j).
  bool Placeable(Point3 x, int32_t moving) const {
    bool ok = true;
    if (variable) {
      centres.ForEachNear(x, r, [&](int32_t j) {
        const double rj = rad[static_cast<size_t>(j)];
        if (j != moving && SquaredDistance(x, pos[static_cast<size_t>(j)]) < rj * rj) ok = false;
      });
      return ok;
    }
    const double r2 = r * r;
    centres.ForEachNear(x, r, [&](int32_t j) {
      if (j != moving && SquaredDistance(x, pos[static_cast<size_t>(j)]) < r2) ok = false;
    });
    return ok;
  }

  // Live centre i's live neighbours within 4 r (variable: 4.25 R), nearest first (as
  // RestrictedVoronoi's lists).
  const std::vector<int32_t>& Neighbours(int32_t i) {
    const auto [it, inserted] = neighbour_cache.try_emplace(i);
    if (!inserted) return it->second;
    const Point3 c = pos[static_cast<size_t>(i)];
    near.clear();
    const double reach = variable ? 4.25 * r : 4 * r;
    centres.ForEachNear(c, reach, [&](int32_t j) {
      if (j == i) return;
      const double d2 = SquaredDistance(c, pos[static_cast<size_t>(j)]);
      if (d2 <= reach * reach) near.emplace_back(d2, j);
    });
    std::sort(near.begin(), near.end());
    it->second.reserve(near.size());
    for (const auto& entry : near) it->second.push_back(entry.second);
    return it->second;
  }

  Face MakeFace(MeshTriangle oriented, Point3 x, int32_t t) const {
    Face f;
    f.oriented = oriented;
    f.key = oriented;
    std::sort(f.key.begin(), f.key.end());
    f.x = x;
    f.triangle = t;
    const Point3 a = pos[static_cast<size_t>(oriented[0])];
    const Point3 b = pos[static_cast<size_t>(oriented[1])];
    const Point3 c = pos[static_cast<size_t>(oriented[2])];
    const double angles[3] = {CornerAngleDeg3D(a, b, c), CornerAngleDeg3D(b, c, a),
                              CornerAngleDeg3D(c, a, b)};
    int largest = 0;
    for (int k = 1; k < 3; ++k) {
      if (angles[k] > angles[largest]) largest = k;
    }
    f.max_deg = angles[largest];
    f.min_deg = std::min({angles[0], angles[1], angles[2]});
    f.obtuse = IsObtuseLargestAngle(f.max_deg) ? largest : -1;
    return f;
  }

  // The restricted Voronoi cells on input triangle t (as RestrictedVoronoi::ForEachCell), the
  // centres in `left` neither getting a cell there nor clipping the others': visit(i, cell) for
  // each centre within 2 r of t; false (nothing visited) when there is none.
  template <typename Visit>
  bool ForEachCellOn(int32_t t, const std::vector<int32_t>& left, Visit&& visit) {
    const Triangle3 tri = mesh.triangle(t);
    const Box3 box = tri.Bounds();
    const Point3 mid = Midpoint(box.lo, box.hi);
    const double half =
        0.5 * std::max({box.hi.x - box.lo.x, box.hi.y - box.lo.y, box.hi.z - box.lo.z});
    const auto is_left = [&](int32_t i) {
      return !left.empty() && std::binary_search(left.begin(), left.end(), i);
    };
    candidates.clear();
    centres.ForEachNear(mid, half + 2 * r, [&](int32_t i) {
      if (is_left(i)) return;
      const Point3 c = pos[static_cast<size_t>(i)];
      if (SquaredDistance(c, ClosestPointOnTriangle(c, tri)) <= 4 * r * r) candidates.push_back(i);
    });
    if (candidates.empty()) return false;
    std::sort(candidates.begin(), candidates.end());
    for (const int32_t i : candidates) {
      const Point3 c = pos[static_cast<size_t>(i)];
      // Variable: the radical planes, and RestrictedVoronoi's bound for them (the plane with q
      // lies at least (d^2 - w) / (2 d) from c, w = R^2 - r_i^2).
      const double ri2 = variable ? rad[static_cast<size_t>(i)] * rad[static_cast<size_t>(i)] : 0;
      const double w = variable ? std::max(r * r - ri2, 0.0) : 0;
      cell = {{tri.a, kTriangleEdge}, {tri.b, kTriangleEdge}, {tri.c, kTriangleEdge}};
      double reach2 = 0;
      for (const CellVertex& v : cell) reach2 = std::max(reach2, SquaredDistance(v.p, c));
      for (const int32_t j : Neighbours(i)) {
        if (cell.empty()) break;
        const Point3 q = pos[static_cast<size_t>(j)];
        if (PowerPlaneBeyondReach(SquaredDistance(c, q), w, reach2)) break;
        if (is_left(j)) continue;
        const double rj = variable ? rad[static_cast<size_t>(j)] : 0;
        const double offset = PowerPlaneOffset(c, ri2, q, rj * rj);
        ClipCell(q - c, offset, j);
        reach2 = 0;
        for (const CellVertex& v : cell) reach2 = std::max(reach2, SquaredDistance(v.p, c));
      }
      visit(i, cell);
    }
    return true;
  }

  // Triangle t's faces into *out and, when `kept` is not null, its cells (of 3 vertices or more);
  // its largest gap (to the nearest centre, none left out) into *gap2 / *far (infinite, at the
  // centroid, when no centre is within 2 r of it). Variable sizing: the gap of a cell vertex is
  // its distance to the cell's centre over that centre's radius, times R (so that it compares
  // with R (1 + kEps) as a uniform gap with r (1 + kEps)).
  void ComputeTriangle(int32_t t, std::vector<Face>* out, double* gap2, Point3* far,
                       std::vector<StoredCell>* kept = nullptr) {
    out->clear();
    if (kept != nullptr) kept->clear();
    const Triangle3 tri = mesh.triangle(t);
    const Vector3 normal = Cross(tri.b - tri.a, tri.c - tri.a);
    const std::vector<int32_t>& left = LeftOut(t);
    *gap2 = 0;
    const auto gap = [&](int32_t i, const std::vector<CellVertex>& c) {
      const Point3 p = pos[static_cast<size_t>(i)];
      const double scale =
          variable ? (r * r) / (rad[static_cast<size_t>(i)] * rad[static_cast<size_t>(i)]) : 1;
      for (const CellVertex& v : c) {
        const double d2 = variable ? SquaredDistance(v.p, p) * scale : SquaredDistance(v.p, p);
        if (d2 > *gap2) *gap2 = d2, *far = v.p;
      }
    };
    const bool plain = left.empty();
    bool any_plain = false;
    if (!plain) {
      static const std::vector<int32_t> kNone;
      any_plain = ForEachCellOn(t, kNone, gap);
    }
    const bool any = ForEachCellOn(t, left, [&](int32_t i, const std::vector<CellVertex>& c) {
      if (plain) gap(i, c);
      if (kept != nullptr && c.size() >= 3) kept->push_back({i, c});
      const Point3 p = pos[static_cast<size_t>(i)];
      for (size_t k = 0; k < c.size(); ++k) {
        const int32_t before = c[(k + c.size() - 1) % c.size()].wall;
        const int32_t after = c[k].wall;
        if (before < 0 || after < 0 || before == after) continue;
        MeshTriangle oriented{i, before, after};
        const Point3 b = pos[static_cast<size_t>(before)], d = pos[static_cast<size_t>(after)];
        if (Dot(Cross(b - p, d - p), normal) < 0) std::swap(oriented[1], oriented[2]);
        out->push_back(MakeFace(oriented, c[k].p, t));
      }
    });
    if (plain) any_plain = any;
    if (!any_plain) {
      *gap2 = std::numeric_limits<double>::infinity();
      *far = {(tri.a.x + tri.b.x + tri.c.x) / 3, (tri.a.y + tri.b.y + tri.c.y) / 3,
              (tri.a.z + tri.b.z + tri.c.z) / 3};
    }
    std::sort(out->begin(), out->end(), [](const Face& a, const Face& b) { return a.key < b.key; });
    out->erase(std::unique(out->begin(), out->end(),
                           [](const Face& a, const Face& b) { return a.key == b.key; }),
               out->end());
  }

  // Sutherland-Hodgman of `cell` by Dot(x, n) <= offset, the new edge labelled `wall` (as
  // restricted_voronoi.cc).
  void ClipCell(Vector3 n, double offset, int32_t wall) {
    clipped.clear();
    const size_t k = cell.size();
    for (size_t i = 0; i < k; ++i) {
      const CellVertex& a = cell[i];
      const CellVertex& b = cell[(i + 1) % k];
      const double fa = Dot(a.p - Point3{}, n) - offset;
      const double fb = Dot(b.p - Point3{}, n) - offset;
      if (fa <= 0) clipped.push_back(a);
      if (fa <= 0 && fb > 0) {
        if (fa < 0)
          clipped.push_back({Lerp(a.p, b.p, fa / (fa - fb)), wall});
        else
          clipped.back().wall = wall;
      } else if (fa > 0 && fb < 0) {
        clipped.push_back({Lerp(a.p, b.p, fa / (fa - fb)), a.wall});
      }
    }
    cell.swap(clipped);
  }

  // --- Changes, logged for undo ---
  // Variable sizing: a moved or new centre gets the sizing's radius there.
  void Move(int32_t id, Point3 p, int32_t t) {
    const auto k = static_cast<size_t>(id);
    if (log.empty()) square_sum_before = square_sum;
    log.push_back({Change::kMoved, id, pos[k], tri[k], variable ? rad[k] : 0});
    centres.Remove(id, pos[k]);
    pos[k] = p;
    tri[k] = t;
    centres.Insert(id, p);
    if (variable) {
      square_sum -= rad[k] * rad[k];
      rad[k] = sizing->RadiusAt(t, p);
      square_sum += rad[k] * rad[k];
    }
  }
  int32_t Add(Point3 p, int32_t t) {
    const auto id = static_cast<int32_t>(pos.size());
    pos.push_back(p);
    tri.push_back(t);
    alive.push_back(1);
    ++alive_count;
    centres.Insert(id, p);
    if (log.empty()) square_sum_before = square_sum;
    log.push_back({Change::kAdded, id, p, t});
    if (variable) {
      rad.push_back(sizing->RadiusAt(t, p));
      square_sum += rad.back() * rad.back();
    }
    return id;
  }
  void Remove(int32_t id) {
    const auto k = static_cast<size_t>(id);
    if (log.empty()) square_sum_before = square_sum;
    log.push_back({Change::kRemoved, id, pos[k], tri[k]});
    centres.Remove(id, pos[k]);
    alive[k] = 0;
    --alive_count;
    if (variable) square_sum -= rad[k] * rad[k];
  }
  void Rollback() {
    for (auto it = log.rbegin(); it != log.rend(); ++it) {
      const auto k = static_cast<size_t>(it->id);
      switch (it->change) {
        case Change::kMoved:
          centres.Remove(it->id, pos[k]);
          pos[k] = it->pos;
          tri[k] = it->tri;
          centres.Insert(it->id, it->pos);
          if (variable) {
            square_sum += it->rad * it->rad - rad[k] * rad[k];
            rad[k] = it->rad;
          }
          break;
        case Change::kAdded:  // the last id: later additions were undone first
          centres.Remove(it->id, pos[k]);
          pos.pop_back();
          tri.pop_back();
          alive.pop_back();
          --alive_count;
          if (variable) {
            square_sum -= rad.back() * rad.back();
            rad.pop_back();
          }
          break;
        case Change::kRemoved:
          alive[k] = 1;
          ++alive_count;
          centres.Insert(it->id, pos[k]);
          if (variable) square_sum += rad[k] * rad[k];
          break;
      }
    }
    log.clear();
  }
  // The positions the logged changes touched, old and new.
  std::vector<Point3> ChangedPoints() const {
    std::vector<Point3> out;
    for (const Logged& l : log) {
      out.push_back(l.pos);
      if (l.change == Change::kMoved) out.push_back(pos[static_cast<size_t>(l.id)]);
    }
    return out;
  }

  // Recomputes the cells of the triangles near the logged changes into eval, with the thin-part
  // rule where it may apply.
  void Evaluate() {
    neighbour_cache.clear();
    const std::vector<Point3> points = ChangedPoints();
    TrianglesNear(points, kFaceReach * r, &eval.tris);
    eval.after.resize(eval.tris.size());
    eval.after_cells.resize(eval.tris.size());
    eval.left_out.clear();
    eval.extended = false;
    eval.covered = true;
    eval.gap2 = 0;
    eval.far_tri = -1;
    if (++eval_stamp == 0) std::fill(eval_stamp_of.begin(), eval_stamp_of.end(), 0), eval_stamp = 1;
    // Near a thin part the cells are kept, to judge their pieces.
    const bool thin = any_zone && std::any_of(eval.tris.begin(), eval.tris.end(), [&](int32_t t) {
                        return zone[static_cast<size_t>(t)] != 0;
                      });
    const bool keep = thin || want_cells;
    const double limit = r * (1 + kEps);
    for (size_t k = 0; k < eval.tris.size(); ++k) {
      const int32_t t = eval.tris[k];
      eval_stamp_of[static_cast<size_t>(t)] = eval_stamp;
      eval_slot[static_cast<size_t>(t)] = static_cast<int32_t>(k);
      double gap2;
      Point3 far;
      ComputeTriangle(t, &eval.after[k], &gap2, &far, keep ? &eval.after_cells[k] : nullptr);
      if (gap2 > eval.gap2) eval.gap2 = gap2, eval.far = far, eval.far_tri = t;
    }
    eval.covered = eval.gap2 <= limit * limit;
    if (thin) ResolvePieces();
  }

  // The cells on triangle t: eval's when it was recomputed, else the live ones.
  const std::vector<StoredCell>& CellsOn(int32_t t) const {
    return InEval(t) ? eval.after_cells[static_cast<size_t>(eval_slot[static_cast<size_t>(t)])]
                     : cells[static_cast<size_t>(t)];
  }

  // Recomputes triangle t (its left-out centres changed) into eval, adding it when new.
  void Recompute(int32_t t) {
    if (!InEval(t)) {
      eval_stamp_of[static_cast<size_t>(t)] = eval_stamp;
      eval_slot[static_cast<size_t>(t)] = static_cast<int32_t>(eval.tris.size());
      eval.tris.push_back(t);
      eval.after.emplace_back();
      eval.after_cells.emplace_back();
      eval.extended = true;
    }
    const auto k = static_cast<size_t>(eval_slot[static_cast<size_t>(t)]);
    double gap2;
    Point3 far;
    ComputeTriangle(t, &eval.after[k], &gap2, &far, &eval.after_cells[k]);
  }

  // The thin-part rule near the change, as RestrictedDelaunayMesh applies it to the whole packing:
  // a moved centre starts with no piece left out; the centres with a cell (or left out) on
  // eval.tris whose cells are all known (every triangle within 2 r of them is in the zone or
  // recomputed) are judged: their pieces not connected to their own are left out, a left-out
  // centre whose connected cell reaches the triangle is put back, and the triangles so changed
  // are recomputed, until nothing changes (CellPieces::kMaxPieceRounds rounds at most).
  void ResolvePieces() {
    std::vector<int32_t> around, changed, ids, judged, reach;
    const auto leave_as = [&](int32_t t, std::vector<int32_t> list) {
      SetLeftOut(t, std::move(list));
      changed.push_back(t);
    };
    for (const Logged& l : log) {
      if (l.change != Change::kMoved) continue;
      TrianglesNear(std::span<const Point3>(&l.pos, 1), 2 * r, &around);
      for (const int32_t u : around) {
        const std::vector<int32_t>& list = LeftOut(u);
        if (!std::binary_search(list.begin(), list.end(), l.id)) continue;
        std::vector<int32_t> rest = list;
        std::erase(rest, l.id);
        leave_as(u, std::move(rest));
      }
    }
    for (int round = 0;; ++round) {
      if (!changed.empty()) {
        std::sort(changed.begin(), changed.end());
        changed.erase(std::unique(changed.begin(), changed.end()), changed.end());
        for (const int32_t u : changed) Recompute(u);
        changed.clear();
      }
      if (round >= CellPieces::kMaxPieceRounds) break;
      ids.clear();
      for (size_t k = 0; k < eval.tris.size(); ++k) {
        for (const StoredCell& c : eval.after_cells[k]) ids.push_back(c.i);
        for (const int32_t i : LeftOut(eval.tris[k])) {
          if (alive[static_cast<size_t>(i)]) ids.push_back(i);
        }
      }
      std::sort(ids.begin(), ids.end());
      ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
      pieces.Clear();
      judged.clear();
      reach.clear();
      for (const int32_t i : ids) {
        const Point3 c = pos[static_cast<size_t>(i)];
        TrianglesNear(std::span<const Point3>(&c, 1), 2 * r, &around);
        const bool known = std::all_of(around.begin(), around.end(), [&](int32_t u) {
          return zone[static_cast<size_t>(u)] != 0 || InEval(u);
        });
        if (!known) continue;
        judged.push_back(i);
        for (const int32_t u : around) {
          reach.push_back(u);
          for (const StoredCell& sc : CellsOn(u)) {
            if (sc.i == i) pieces.Add(u, i, sc.cell);
          }
        }
      }
      if (judged.empty()) break;
      pieces.Resolve([&](int32_t i) { return static_cast<int64_t>(tri[static_cast<size_t>(i)]); });
      std::sort(reach.begin(), reach.end());
      reach.erase(std::unique(reach.begin(), reach.end()), reach.end());
      for (const int32_t u : reach) {
        const std::vector<int32_t>& list = LeftOut(u);
        if (list.empty()) continue;
        std::vector<int32_t> rest;
        for (const int32_t i : list) {
          if (!std::binary_search(judged.begin(), judged.end(), i) || !pieces.Reaches(i, u)) {
            rest.push_back(i);
          }
        }
        if (rest.size() != list.size()) leave_as(u, std::move(rest));
      }
      for (const auto& [t, i] : pieces.detached()) {
        std::vector<int32_t> list = LeftOut(static_cast<int32_t>(t));
        list.push_back(i);
        leave_as(static_cast<int32_t>(t), std::move(list));
      }
      if (changed.empty()) break;
    }
    if (eval.extended) {
      // Back in triangle order.
      std::vector<size_t> order(eval.tris.size());
      for (size_t k = 0; k < order.size(); ++k) order[k] = k;
      std::sort(order.begin(), order.end(),
                [&](size_t x, size_t y) { return eval.tris[x] < eval.tris[y]; });
      std::vector<int32_t> tris;
      std::vector<std::vector<Face>> after;
      std::vector<std::vector<StoredCell>> after_cells;
      for (const size_t k : order) {
        tris.push_back(eval.tris[k]);
        after.push_back(std::move(eval.after[k]));
        after_cells.push_back(std::move(eval.after_cells[k]));
      }
      eval.tris = std::move(tris);
      eval.after = std::move(after);
      eval.after_cells = std::move(after_cells);
      for (size_t k = 0; k < eval.tris.size(); ++k) {
        eval_slot[static_cast<size_t>(eval.tris[k])] = static_cast<int32_t>(k);
      }
    }
  }

  // Makes eval the live state: its faces, cells and left-out centres.
  void Commit() {
    for (size_t k = 0; k < eval.tris.size(); ++k) {
      const auto t = static_cast<size_t>(eval.tris[k]);
      faces[t] = std::move(eval.after[k]);
      if (zone[t] != 0) cells[t] = std::move(eval.after_cells[k]);
    }
    for (auto& [t, list] : eval.left_out) left_out[static_cast<size_t>(t)] = std::move(list);
    eval.left_out.clear();
  }

  // The tally of the faces over eval.tris, live (before) or recomputed (after), each face once.
  ObtuseTally TallyOf(bool after) const {
    std::vector<const Face*> all;
    for (size_t k = 0; k < eval.tris.size(); ++k) {
      const std::vector<Face>& list =
          after ? eval.after[k] : faces[static_cast<size_t>(eval.tris[k])];
      for (const Face& f : list) all.push_back(&f);
    }
    std::sort(all.begin(), all.end(), [](const Face* a, const Face* b) { return a->key < b->key; });
    ObtuseTally tally;
    for (size_t k = 0; k < all.size(); ++k) {
      if (k > 0 && all[k]->key == all[k - 1]->key) continue;
      AddToTally(*all[k], &tally);
    }
    return tally;
  }

  // Whether the mesh stays edge-manifold where it changed: every edge of a face that appeared or
  // vanished is, after the change, in two faces or none (closed input) or at most two (open), and
  // on a closed input every moved or new centre is a vertex.
  bool ManifoldAfter() {
    std::vector<MeshTriangle> before_keys, after_keys, changed;
    for (size_t k = 0; k < eval.tris.size(); ++k) {
      for (const Face& f : faces[static_cast<size_t>(eval.tris[k])]) before_keys.push_back(f.key);
      for (const Face& f : eval.after[k]) after_keys.push_back(f.key);
    }
    for (auto* keys : {&before_keys, &after_keys}) {
      std::sort(keys->begin(), keys->end());
      keys->erase(std::unique(keys->begin(), keys->end()), keys->end());
    }
    std::set_symmetric_difference(before_keys.begin(), before_keys.end(), after_keys.begin(),
                                  after_keys.end(), std::back_inserter(changed));
    if (changed.empty()) return true;
    if (closed) {
      for (const Logged& l : log) {
        if (l.change == Change::kRemoved) continue;
        const bool found = std::any_of(after_keys.begin(), after_keys.end(), [&](const auto& f) {
          return f[0] == l.id || f[1] == l.id || f[2] == l.id;
        });
        if (!found && alive[static_cast<size_t>(l.id)]) return false;
      }
    }
    // The edges to count, then every face of the changed mesh within reach counted on them.
    std::vector<uint64_t> edges;
    const auto edge_key = [](int32_t a, int32_t b) {
      const auto lo = static_cast<uint64_t>(std::min(a, b));
      const auto hi = static_cast<uint64_t>(std::max(a, b));
      return (lo << 32) | hi;
    };
    for (const MeshTriangle& f : changed) {
      for (int e = 0; e < 3; ++e) {
        const int32_t a = f[e], b = f[(e + 1) % 3];
        if (alive[static_cast<size_t>(a)] && alive[static_cast<size_t>(b)]) {
          edges.push_back(edge_key(a, b));
        }
      }
    }
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    if (edges.empty()) return true;
    std::vector<int32_t> in_region = eval.tris;  // sorted
    std::vector<int32_t> wide;
    std::vector<Point3> reach_from = ChangedPoints();
    if (eval.extended) {
      // The thin-part rule recomputed triangles farther away: look around their changed faces.
      for (size_t k = 0; k < eval.tris.size(); ++k) {
        for (const Face& f : eval.after[k]) {
          if (std::binary_search(changed.begin(), changed.end(), f.key)) reach_from.push_back(f.x);
        }
      }
    }
    TrianglesNear(reach_from, kManifoldReach * r, &wide);
    std::vector<MeshTriangle> view = after_keys;
    for (const int32_t t : wide) {
      if (std::binary_search(in_region.begin(), in_region.end(), t)) continue;
      for (const Face& f : faces[static_cast<size_t>(t)]) view.push_back(f.key);
    }
    std::sort(view.begin(), view.end());
    view.erase(std::unique(view.begin(), view.end()), view.end());
    std::vector<int> count(edges.size(), 0);
    for (const MeshTriangle& f : view) {
      for (int e = 0; e < 3; ++e) {
        const uint64_t key = edge_key(f[e], f[(e + 1) % 3]);
        const auto it = std::lower_bound(edges.begin(), edges.end(), key);
        if (it != edges.end() && *it == key) ++count[static_cast<size_t>(it - edges.begin())];
      }
    }
    for (const int c : count) {
      if (c > 2 || (closed && c == 1)) return false;
    }
    return true;
  }

  enum class Criterion { kLessObtuse, kMoreDisks, kFewerDisks, kCovered };
  // Keeps the logged changes when the packing stays maximal near them (eval must be current),
  // the faces there get less obtuse and stay edge-manifold; else undoes them. The obtuse change
  // when kept.
  // With kMoreDisks or kFewerDisks (density tuning) the criterion is the net disk count instead
  // (variable sizing: and the density, sum r_i^2, the same way), and the mesh is not judged;
  // kCovered keeps any covered change (moves that open no gap).
  std::optional<int64_t> Decide(PhaseAttempt* attempt,
                                Criterion criterion = Criterion::kLessObtuse) {
    if (!eval.covered) return Fail();
    int32_t moved = 0, added = 0, removed = 0;
    for (const Logged& l : log) {
      if (l.change == Change::kMoved) ++moved;
      if (l.change == Change::kAdded) ++added;
      if (l.change == Change::kRemoved) ++removed;
    }
    ObtuseTally before, after;
    if (criterion == Criterion::kLessObtuse) {
      before = TallyOf(false);
      after = TallyOf(true);
      if (!after.Improves(before)) return Fail();
      if (!ManifoldAfter()) return Fail();
    } else if ((criterion == Criterion::kMoreDisks && added <= removed) ||
               (criterion == Criterion::kFewerDisks && added >= removed)) {
      return Fail();
    } else if (variable &&
               ((criterion == Criterion::kMoreDisks && square_sum <= square_sum_before) ||
                (criterion == Criterion::kFewerDisks && square_sum >= square_sum_before))) {
      // Variable sizing: the density (the sum of r_i^2) must move the same way as the count.
      return Fail();
    }
    // A moved centre moved once counts once; a disk put for one taken counts as moved.
    std::vector<int32_t> ids;
    for (const Logged& l : log) {
      if (l.change == Change::kMoved) ids.push_back(l.id);
    }
    std::sort(ids.begin(), ids.end());
    moved = static_cast<int32_t>(std::unique(ids.begin(), ids.end()) - ids.begin());
    attempt->applied = true;
    attempt->moved = moved + std::min(added, removed);
    attempt->injected = std::max(0, added - removed);
    attempt->ejected = std::max(0, removed - added);
    Commit();
    log.clear();
    return criterion == Criterion::kLessObtuse ? after.count - before.count : added - removed;
  }
  std::nullopt_t Fail() {
    Rollback();
    return std::nullopt;
  }

  // Fills what the logged changes left uncovered at its farthest points (each a restricted
  // Voronoi vertex, farther than r from every centre: no conflict), at most `max_new` disks.
  // Leaves eval current; false when it cannot.
  bool Fill(int max_new) {
    for (int added = 0;; ++added) {
      Evaluate();
      if (eval.covered) return true;
      if (added >= max_new || eval.far_tri < 0) return false;
      if (!Placeable(eval.far, -1)) return false;
      Add(eval.far, eval.far_tri);
    }
  }

  // --- The operations, each on an obtuse face; the obtuse change when kept ---
  std::optional<int64_t> TryMove(int32_t c, Point3 target, PhaseAttempt* attempt) {
    const auto projected = Project(target);
    if (!projected.has_value()) return std::nullopt;
    const auto [x, t] = *projected;
    if (SquaredDistance(x, pos[static_cast<size_t>(c)]) <= kRoundOff * r * r) return std::nullopt;
    if (!Placeable(x, c)) return std::nullopt;
    Move(c, x, t);
    Evaluate();
    return Decide(attempt);
  }

  std::optional<int64_t> Relocate(const Face& face, int corner, int effort, PhaseAttempt* attempt) {
    const int32_t c = face.oriented[static_cast<size_t>(corner)];
    const Point3 p = pos[static_cast<size_t>(c)];
    if (corner == face.obtuse) {
      // Out of the sphere on the opposite edge as diameter: the angle at c becomes at most 90.
      const Point3 a = pos[static_cast<size_t>(face.oriented[(corner + 1) % 3])];
      const Point3 b = pos[static_cast<size_t>(face.oriented[(corner + 2) % 3])];
      const Point3 m = Midpoint(a, b);
      const double rho = 0.5 * Distance(a, b);
      const Vector3 out = p - m;
      const double len = Length(out);
      if (len > kRoundOff * r) {
        for (const double push : kPushes) {
          const auto kept = TryMove(c, m + (rho * (1 + push) / len) * out, attempt);
          if (kept.has_value()) return kept;
        }
      }
    }
    for (int s = 0; s < kRelocationSamples * effort; ++s) {
      Vector3 d;
      do {
        d = {UniformReal(rng, -1, 1), UniformReal(rng, -1, 1), UniformReal(rng, -1, 1)};
      } while (SquaredLength(d) > 1);
      const auto kept = TryMove(c, p + (kJiggle * Rad(c)) * d, attempt);
      if (kept.has_value()) return kept;
    }
    return std::nullopt;
  }

  std::optional<int64_t> Eject(int32_t p, PhaseAttempt* attempt,
                               Criterion criterion = Criterion::kLessObtuse) {
    const Point3 old = pos[static_cast<size_t>(p)];
    for (const double pull : kAttract) {
      // The disks meeting p's (variable: |p - q| <= r_p + r_q).
      std::vector<std::pair<double, int32_t>> around;
      centres.ForEachNear(old, 2 * r, [&](int32_t j) {
        const double d2 = SquaredDistance(old, pos[static_cast<size_t>(j)]);
        const double meet = variable ? Rad(p) + Rad(j) : 0;
        if (j != p && (variable ? d2 <= meet * meet : d2 <= 4 * r * r)) around.emplace_back(d2, j);
      });
      std::sort(around.begin(), around.end());
      Remove(p);
      for (const auto& [d2, q] : around) {
        const Point3 at = pos[static_cast<size_t>(q)];
        const auto projected = Project(Lerp(at, old, pull));
        if (projected.has_value() && Placeable(projected->first, q)) {
          Move(q, projected->first, projected->second);
        }
      }
      Evaluate();
      const auto kept = Decide(attempt, criterion);
      if (kept.has_value()) return kept;
    }
    return std::nullopt;
  }

  std::optional<int64_t> Inject(const Face& face, PhaseAttempt* attempt,
                                Criterion criterion = Criterion::kLessObtuse) {
    std::vector<int32_t> holders;
    centres.ForEachNear(face.x, r, [&](int32_t j) {
      const double rj = Rad(j);
      if (SquaredDistance(face.x, pos[static_cast<size_t>(j)]) < rj * rj) holders.push_back(j);
    });
    if (holders.size() > kMaxHolders) return std::nullopt;
    std::sort(holders.begin(), holders.end());
    for (const int32_t h : holders) Remove(h);
    if (!Placeable(face.x, -1)) return Fail();
    Add(face.x, face.triangle);
    if (!Fill(kMaxNewDisks)) return Fail();
    return Decide(attempt, criterion);
  }

  std::optional<int64_t> Resample(const Face& face, double reach_radii, PhaseAttempt* attempt) {
    std::vector<std::pair<double, int32_t>> around;
    const double reach = reach_radii * RadiusAt(face.triangle, face.x);
    centres.ForEachNear(face.x, reach, [&](int32_t j) {
      const double d2 = SquaredDistance(face.x, pos[static_cast<size_t>(j)]);
      if (d2 <= reach * reach) around.emplace_back(d2, j);
    });
    std::sort(around.begin(), around.end());
    if (around.size() > kResamplingDisks) around.resize(kResamplingDisks);
    if (around.empty()) return std::nullopt;
    for (const auto& entry : around) Remove(entry.second);
    // Darts uniform over the input triangles near the freed region.
    std::vector<int32_t> region;
    const Point3 x = face.x;
    TrianglesNear(std::span<const Point3>(&x, 1), reach + r, &region);
    std::vector<double> cumulative;
    double total = 0;
    for (const int32_t t : region) cumulative.push_back(total += mesh.triangle_area(t));
    for (size_t dart = 0; dart < 4 * around.size() && total > 0; ++dart) {
      const double u = UniformReal(rng, 0, total);
      const size_t k = static_cast<size_t>(std::min<ptrdiff_t>(
          std::upper_bound(cumulative.begin(), cumulative.end(), u) - cumulative.begin(),
          static_cast<ptrdiff_t>(region.size()) - 1));
      const Triangle3 t = mesh.triangle(region[k]);
      double s = UniformUnit(rng), v = UniformUnit(rng);
      if (s + v > 1) s = 1 - s, v = 1 - v;
      const Point3 p = t.a + s * (t.b - t.a) + v * (t.c - t.a);
      if (Placeable(p, -1)) Add(p, region[k]);
    }
    if (!Fill(kMaxNewDisks)) return Fail();
    return Decide(attempt);
  }

  // Takes `packing`'s centres and builds the live mesh.
  absl::Status Build(const SurfacePacking& packing, const RunControl& control) {
    pos = packing.centres;
    tri = packing.triangles;
    if (variable) {
      rad = packing.radii;
      square_sum = 0;
      for (const double ri : rad) square_sum += ri * ri;
    }
    alive.assign(pos.size(), 1);
    alive_count = static_cast<int64_t>(pos.size());
    for (size_t i = 0; i < pos.size(); ++i) centres.Insert(static_cast<int32_t>(i), pos[i]);
    double gap2;
    Point3 far;
    for (int64_t t = 0; t < mesh.triangle_count(); ++t) {
      if (control.ShouldStopAt(t)) return control.StopStatus();
      const auto k = static_cast<size_t>(t);
      ComputeTriangle(static_cast<int32_t>(t), &faces[k], &gap2, &far,
                      zone[k] != 0 ? &cells[k] : nullptr);
    }
    if (any_zone) {
      // The thin-part rule over the whole zone, as from a change there.
      eval.tris.clear();
      eval.after.clear();
      eval.after_cells.clear();
      eval.left_out.clear();
      eval.extended = false;
      if (++eval_stamp == 0) {
        std::fill(eval_stamp_of.begin(), eval_stamp_of.end(), 0), eval_stamp = 1;
      }
      for (int64_t t = 0; t < mesh.triangle_count(); ++t) {
        const auto k = static_cast<size_t>(t);
        if (zone[k] == 0) continue;
        eval_stamp_of[k] = eval_stamp;
        eval_slot[k] = static_cast<int32_t>(eval.tris.size());
        eval.tris.push_back(static_cast<int32_t>(t));
        eval.after.push_back(faces[k]);
        eval.after_cells.push_back(cells[k]);
      }
      ResolvePieces();
      Commit();
    }
    neighbour_cache.clear();
    return absl::OkStatus();
  }

  // The live centres in a dense order.
  SurfacePacking Packed() const {
    SurfacePacking out;
    out.radius = r;
    out.centres.reserve(static_cast<size_t>(alive_count));
    out.triangles.reserve(static_cast<size_t>(alive_count));
    for (size_t i = 0; i < pos.size(); ++i) {
      if (!alive[i]) continue;
      out.centres.push_back(pos[i]);
      out.triangles.push_back(tri[i]);
      if (variable) out.radii.push_back(rad[i]);
    }
    if (variable && !out.radii.empty()) {
      out.radius = *std::min_element(out.radii.begin(), out.radii.end());
    }
    return out;
  }

  // N pi (r / 2)^2 / area(S); variable sizing: sum pi (r_i / 2)^2 / area(S).
  double Density() const {
    if (variable) return (std::numbers::pi / 4) * square_sum / mesh.area();
    return static_cast<double>(alive_count) * (std::numbers::pi / 4) * r * r / mesh.area();
  }
};

// Both tuners' checks of a packing given to Create.
// `sizing` is the variable sizing, or null for a uniform packing.
absl::Status CheckSurfacePacking(const SurfaceMesh& mesh, const SurfacePacking& packing,
                                 const SurfaceSizing* sizing) {
  if (packing.variable() && sizing == nullptr) {
    return absl::InvalidArgumentError(
        "a variable surface packing is tuned with its sizing (the per-vertex radii)");
  }
  if (!packing.variable() && sizing != nullptr) {
    return absl::InvalidArgumentError("a sizing was given for a packing of uniform radius");
  }
  if (packing.centres.size() != packing.triangles.size()) {
    return absl::InvalidArgumentError("the packing's centres and triangles differ in number");
  }
  if (packing.variable() && packing.radii.size() != packing.centres.size()) {
    return absl::InvalidArgumentError("the packing's centres and radii differ in number");
  }
  for (size_t i = 0; i < packing.triangles.size(); ++i) {
    if (packing.triangles[i] < 0 || packing.triangles[i] >= mesh.triangle_count()) {
      return absl::InvalidArgumentError(
          absl::StrCat("centre ", i, ": triangle ", packing.triangles[i], " is out of range"));
    }
    if (sizing == nullptr) continue;
    // r_i = r(p_i): the radius the tuner would give the centre where it is.
    const double want = sizing->RadiusAt(packing.triangles[i], packing.centres[i]);
    if (!(std::abs(packing.radii[i] - want) <= 1e-6 * want)) {
      return absl::InvalidArgumentError(
          absl::StrFormat("centre %d has the radius %.17g, but the sizing gives %.17g there", i,
                          packing.radii[i], want));
    }
  }
  if (packing.centres.size() < 4) {
    return absl::FailedPreconditionError("the packing has too few disks to tune");
  }
  if (packing.centres.size() >= static_cast<size_t>(std::numeric_limits<int32_t>::max() / 2)) {
    return absl::FailedPreconditionError("the packing has too many disks to tune");
  }
  return absl::OkStatus();
}

}  // namespace

struct SurfaceNonObtuseTuner::State : SurfaceLive {
  State(SurfaceMesh m, double radius, const NonObtuseOptions& o, const SurfaceSizing* sizing)
      : SurfaceLive(std::move(m), radius, o.seed, sizing), options(o) {}
  NonObtuseOptions options;
  MeshQuality initial_quality;
  double quality_unit = 0;  // the edge length unit of the figures: the initial largest radius
  std::vector<Target> targets;
  size_t next = 0;
  int64_t pass_repairs = 0;
  int idle_passes = 0;
  bool started = false;
  RunControl::Clock::time_point start;
};

SurfaceNonObtuseTuner::SurfaceNonObtuseTuner(std::unique_ptr<State> state)
    : state_(std::move(state)) {}
SurfaceNonObtuseTuner::SurfaceNonObtuseTuner(SurfaceNonObtuseTuner&&) noexcept = default;
SurfaceNonObtuseTuner& SurfaceNonObtuseTuner::operator=(SurfaceNonObtuseTuner&&) noexcept = default;
SurfaceNonObtuseTuner::~SurfaceNonObtuseTuner() = default;

absl::StatusOr<SurfaceNonObtuseTuner> SurfaceNonObtuseTuner::CreateWith(
    const SurfaceMesh& mesh, const SurfaceSizing* sizing, const SurfacePacking& packing,
    const NonObtuseOptions& options, const RunControl& control) {
  RETURN_IF_ERROR(CheckNonObtuseOptions(options));
  RETURN_IF_ERROR(CheckSurfacePacking(mesh, packing, sizing));
  try {
    ASSIGN_OR_RETURN(SurfaceTriangleMesh initial, RestrictedDelaunayMesh(mesh, packing, control));
    auto state = std::make_unique<State>(
        mesh, sizing != nullptr ? sizing->max_radius() : packing.radius, options, sizing);
    State& s = *state;
    RETURN_IF_ERROR(s.Build(packing, control));
    s.quality_unit = packing.max_radius();
    s.initial_quality = SurfaceMeshQuality(initial, s.quality_unit);
    SurfaceNonObtuseTuner tuner(std::move(state));
    tuner.progress_.disk_count = tuner.state_->alive_count;
    tuner.progress_.density = tuner.state_->Density();
    tuner.progress_.obtuse_count = tuner.state_->initial_quality.obtuse_count;
    tuner.progress_.max_angle_deg = tuner.state_->initial_quality.max_angle_deg;
    return tuner;
  } catch (const std::bad_alloc&) {
    return absl::ResourceExhaustedError("out of memory while building the surface mesh to tune");
  }
}

SurfacePacking SurfaceNonObtuseTuner::packing() const { return state_->Packed(); }

bool SurfaceNonObtuseTuner::StartPass() {
  State& s = *state_;
  s.targets.clear();
  s.next = 0;
  s.pass_repairs = 0;
  std::vector<const Face*> all;
  for (const std::vector<Face>& list : s.faces) {
    for (const Face& f : list) all.push_back(&f);
  }
  std::sort(all.begin(), all.end(), [](const Face* a, const Face* b) { return a->key < b->key; });
  int64_t obtuse = 0;
  double max_angle = 0;
  for (size_t k = 0; k < all.size(); ++k) {
    if (k > 0 && all[k]->key == all[k - 1]->key) continue;
    const Face& f = *all[k];
    max_angle = std::max(max_angle, f.max_deg);
    if (f.obtuse < 0) continue;
    ++obtuse;
    const int32_t v = f.oriented[static_cast<size_t>(f.obtuse)];
    s.targets.push_back({v, s.pos[static_cast<size_t>(v)]});
  }
  progress_.obtuse_count = obtuse;
  progress_.max_angle_deg = max_angle;
  return BeginPass(&s.targets, s.rng, &progress_);
}

absl::StatusOr<SurfaceNonObtuseResult> SurfaceNonObtuseTuner::Finish(NonObtuseStop stop) {
  State& s = *state_;
  SurfaceNonObtuseResult result;
  SetRunFigures(s.alive_count, s.Density(), s.start, RunControl::Clock::now(), &progress_);
  result.initial_quality = s.initial_quality;
  if (EndsWithoutMesh(stop)) {
    result.stop = stop;
    result.progress = progress_;
    return result;
  }
  const SurfacePacking packed = packing();
  ASSIGN_OR_RETURN(const SurfaceTriangleMesh mesh, RestrictedDelaunayMesh(s.mesh, packed));
  result.final_quality = SurfaceMeshQuality(mesh, s.quality_unit);
  for (const MeshTriangle& f : mesh.triangles) {
    const Point3 a = mesh.vertices[static_cast<size_t>(f[0])];
    const Point3 b = mesh.vertices[static_cast<size_t>(f[1])];
    const Point3 c = mesh.vertices[static_cast<size_t>(f[2])];
    const double largest =
        std::max({CornerAngleDeg3D(a, b, c), CornerAngleDeg3D(b, c, a), CornerAngleDeg3D(c, a, b)});
    if (!IsObtuseLargestAngle(largest)) continue;
    if (result.obtuse_left.size() >= kMaxTrianglesReported) break;
    result.obtuse_left.push_back({f, {a, b, c}, largest});
  }
  stop = StopForFinalMesh(stop, result.final_quality, &progress_);
  if (const int64_t left = result.final_quality.obtuse_count; left > 0) {
    const SurfaceObtuseTriangle& e = result.obtuse_left.front();
    result.reason = absl::StrFormat(
        "%d obtuse triangle%s left (largest angle %.2f degrees): they resisted relocation, "
        "ejection, injection and local resampling of their vertices, e.g. (%.6g, %.6g, %.6g), "
        "(%.6g, %.6g, %.6g), (%.6g, %.6g, %.6g), %.2f degrees",
        left, left == 1 ? " is" : "s are", progress_.max_angle_deg, e.corner[0].x, e.corner[0].y,
        e.corner[0].z, e.corner[1].x, e.corner[1].y, e.corner[1].z, e.corner[2].x, e.corner[2].y,
        e.corner[2].z, e.max_angle_deg);
  }
  result.stop = stop;
  result.progress = progress_;
  return result;
}

absl::StatusOr<std::optional<SurfaceNonObtuseResult>> SurfaceNonObtuseTuner::Run(
    const RunControl& control, RunControl::Clock::time_point slice_end) {
  State& s = *state_;
  const auto now = RunControl::Clock::now;
  try {
    if (!s.started) {
      s.started = true;
      s.start = now();
      if (!StartPass()) return Finish(NonObtuseStop::kNonObtuse);
    }
    const NonObtuseOptions& o = s.options;
    for (int64_t k = 0;; ++k) {
      RunControl::Clock::time_point t;
      const RunCheck check = CheckBeforeAttempt(o, progress_, control, s.start, slice_end, k,
                                                /*look_at_clock=*/true, &t);
      if (check == RunCheck::kSliceEnded) {
        return EndSlice(s.alive_count, s.Density(), s.start, t, &progress_);
      }
      if (check != RunCheck::kGoOn) return Finish(StopFor<NonObtuseStop>(check));
      if (s.next >= s.targets.size()) {
        if (!MayPassAgain(o, s.pass_repairs, progress_.passes, &s.idle_passes)) {
          return Finish(NonObtuseStop::kObtuseLeft);
        }
        if (!StartPass()) return Finish(NonObtuseStop::kNonObtuse);
        continue;
      }
      const Target target = s.targets[s.next++];
      const auto v = static_cast<size_t>(target.vertex);
      if (!s.alive[v] || !(s.pos[v] == target.position)) continue;
      // Its obtuse face now, preferring one where it is the obtuse corner.
      std::vector<int32_t> near;
      const Point3 at = target.position;
      s.TrianglesNear(std::span<const Point3>(&at, 1), kFaceReach * s.r, &near);
      std::optional<Face> face;
      for (const int32_t tr : near) {
        for (const Face& f : s.faces[static_cast<size_t>(tr)]) {
          if (f.obtuse < 0) continue;
          const bool has =
              f.key[0] == target.vertex || f.key[1] == target.vertex || f.key[2] == target.vertex;
          if (!has) continue;
          const bool at_obtuse = f.oriented[static_cast<size_t>(f.obtuse)] == target.vertex;
          if (!face.has_value() ||
              (at_obtuse && face->oriented[static_cast<size_t>(face->obtuse)] != target.vertex)) {
            face = f;
          }
        }
      }
      if (!face.has_value()) continue;
      const int effort = RepairEffort(progress_.passes);
      PhaseAttempt attempt;
      RepairKind kind = RepairKind::kNone;
      std::optional<int64_t> change;
      // 1. relocation: the obtuse vertex, then the other two.
      for (int j = 0; j < 3 && !change.has_value(); ++j) {
        change = s.Relocate(*face, (face->obtuse + j) % 3, effort, &attempt);
      }
      if (change.has_value()) kind = RepairKind::kRelocation;
      // 2. ejection of the obtuse vertex.
      if (!change.has_value()) {
        change = s.Eject(face->oriented[static_cast<size_t>(face->obtuse)], &attempt);
        if (change.has_value()) kind = RepairKind::kEjection;
      }
      // 3. injection at the triple point.
      if (!change.has_value()) {
        change = s.Inject(*face, &attempt);
        if (change.has_value()) kind = RepairKind::kInjection;
      }
      // 4. local resampling, on later passes.
      if (!change.has_value() && effort >= kResamplingFromEffort) {
        const int tries = kResamplingTries * effort;
        for (int j = 0; j < tries && !change.has_value(); ++j) {
          change = s.Resample(*face, 1.2 + 1.8 * j / std::max(1, tries - 1), &attempt);
        }
        if (change.has_value()) kind = RepairKind::kResampling;
      }
      progress_ += attempt;
      if (change.has_value()) {
        progress_.obtuse_count += *change;
        ++s.pass_repairs;
      }
      CountRepair(kind, &progress_);
    }
  } catch (const std::bad_alloc&) {
    return absl::ResourceExhaustedError("out of memory while tuning the surface mesh");
  }
}

absl::StatusOr<SurfaceNonObtuseResult> SurfaceNonObtuseTuner::RunToStop(const RunControl& control) {
  return RunSlicesToStop<SurfaceNonObtuseResult>(
      [&](RunControl::Clock::time_point end) { return Run(control, end); });
}

// --- Density tuning ---

struct SurfaceDensityTuner::State : SurfaceLive {
  State(SurfaceMesh m, double radius, const TuningOptions& o, const SurfaceSizing* sizing)
      : SurfaceLive(std::move(m), radius, o.seed, sizing), options(o) {}
  TuningOptions options;
  bool up = true;   // towards a higher density
  double unit = 0;  // one disk's worth of density
  // The direction's phases in order (the named one alone), and the one running.
  std::vector<TuningPhase> phases;
  size_t stage = 0;
  // The stall window (DensityTuner's rule).
  int64_t window_attempts = 0, window_start_disks = 0;
  bool started = false;
  RunControl::Clock::time_point start;

  void EnterStage() {
    window_attempts = 0;
    window_start_disks = alive_count;
  }

  // The live centres within 2 r of centre p (their disks of radius r meet p's; variable: within
  // r_p + r_j), sorted.
  std::vector<int32_t> NeighboursOf(int32_t p) const {
    std::vector<int32_t> out;
    const Point3 c = pos[static_cast<size_t>(p)];
    centres.ForEachNear(c, 2 * r, [&](int32_t j) {
      const double d2 = SquaredDistance(c, pos[static_cast<size_t>(j)]);
      const double meet = variable ? Rad(p) + Rad(j) : 0;
      if (j != p && (variable ? d2 < meet * meet : d2 < 4 * r * r)) out.push_back(j);
    });
    std::sort(out.begin(), out.end());
    return out;
  }

  // A disk in a loose spot: of a few drawn, the one with the fewest neighbours within 2 r (as the
  // planar phase's loose preference).
  int32_t LooseDiskDrawn() {
    int32_t best = -1;
    size_t best_count = 0;
    for (int k = 0; k < 64 && !(best >= 0 && k >= 4); ++k) {
      const auto i = static_cast<int32_t>(UniformIndex(rng, pos.size()));
      if (!alive[static_cast<size_t>(i)]) continue;
      const size_t count = NeighboursOf(i).size();
      if (best < 0 || count < best_count) best_count = count, best = i;
    }
    return best;
  }

  // Neighbour-repeller injection (paper section 2, phase II) on S: p's neighbours, in a random
  // order, are each pushed away from p (to the farthest of 0.9, 0.6 and 0.3 r on, projected on S,
  // where no other centre is within r); the first push that uncovers a gap has it filled at its
  // farthest points, as void-diameter injection does, and the attempt is kept when that added
  // disks. Pushes that open no gap stay (they relax the neighbourhood, as the planar phase's
  // keep_moves_without_gap), and then void-diameter injection is tried at p's farthest triple
  // point.
  void Repel(int32_t p, PhaseAttempt* attempt) {
    std::vector<int32_t> around = NeighboursOf(p);
    for (size_t k = around.size(); k > 1; --k) {
      std::swap(around[k - 1], around[UniformIndex(rng, k)]);
    }
    const Point3 pc = pos[static_cast<size_t>(p)];
    int32_t pushed = 0;
    for (const int32_t q : around) {
      const Point3 qc = pos[static_cast<size_t>(q)];
      const Vector3 away = qc - pc;
      const double length = Length(away);
      if (length <= kRoundOff * r) continue;
      bool moved = false;
      for (const double push : {0.9, 0.6, 0.3}) {
        const auto projected = Project(qc + (push * Rad(q) / length) * away);
        if (!projected.has_value()) continue;
        if (SquaredDistance(projected->first, qc) <= kRoundOff * r * r) continue;
        if (!Placeable(projected->first, q)) continue;
        Move(q, projected->first, projected->second);
        moved = true;
        break;
      }
      if (!moved) continue;
      Evaluate();
      if (eval.covered) {
        ++pushed;
        continue;
      }
      // A gap: filled at its farthest points, or the whole attempt undone.
      if (!Fill(kMaxNewDisks)) {
        Rollback();
        return;
      }
      Decide(attempt, Criterion::kMoreDisks);
      return;
    }
    if (pushed > 0) {
      Evaluate();
      Decide(attempt, Criterion::kCovered);
    }
    // No gap: void-diameter injection at p's farthest triple point.
    std::vector<int32_t> near_tris;
    TrianglesNear(std::span<const Point3>(&pc, 1), kFaceReach * r, &near_tris);
    std::optional<Face> far;
    double far_d2 = -1;
    for (const int32_t t : near_tris) {
      for (const Face& f : faces[static_cast<size_t>(t)]) {
        if (f.key[0] != p && f.key[1] != p && f.key[2] != p) continue;
        const double d2 = SquaredDistance(f.x, pc);
        if (d2 > far_d2) far_d2 = d2, far = f;
      }
    }
    if (!far.has_value()) return;
    PhaseAttempt injected;
    Inject(*far, &injected, Criterion::kMoreDisks);
    attempt->applied = attempt->applied || injected.applied;
    attempt->moved += injected.moved;
    attempt->injected += injected.injected;
  }

  // Void-diameter (sifted-disk) ejection (paper section 3, phase I) on S: disk a and a random
  // neighbour b are removed; the corners of the void they leave (restricted to the input
  // triangles: the vertices of the cells farther than r from their centre and the cells' edges'
  // crossings with the sphere of radius r about it) must all lie within r of one new centre x,
  // drawn in the box of the balls of radius r about them and projected on S, in no other disk;
  // kept when the void is then covered (checked on the cells, as every change).
  void Sift(int32_t a, PhaseAttempt* attempt) {
    const std::vector<int32_t> around = NeighboursOf(a);
    if (around.empty()) return;
    const int32_t b = around[UniformIndex(rng, around.size())];
    Remove(a);
    Remove(b);
    want_cells = true;
    Evaluate();
    want_cells = false;
    // Covered without a new disk: an ejection of two, which this phase does not do (as the
    // planar phase).
    if (eval.covered) {
      Rollback();
      return;
    }
    std::vector<Point3> corners;
    for (const std::vector<StoredCell>& list : eval.after_cells) {
      for (const StoredCell& sc : list) {
        const Point3 c = pos[static_cast<size_t>(sc.i)];
        const double rc = Rad(sc.i);  // r when uniform
        const std::vector<CellVertex>& cell = sc.cell;
        for (size_t k = 0; k < cell.size(); ++k) {
          const Point3 u = cell[k].p, v = cell[(k + 1) % cell.size()].p;
          const double du = SquaredDistance(u, c) - rc * rc, dv = SquaredDistance(v, c) - rc * rc;
          if (du > 0) corners.push_back(u);
          if ((du > 0) == (dv > 0)) continue;
          // |u + s (v - u) - c|^2 = r^2 for s in [0, 1].
          const Vector3 d = v - u, w = u - c;
          const double qa = SquaredLength(d), qb = 2 * Dot(w, d), qc = du;
          const double disc = std::max(0.0, qb * qb - 4 * qa * qc);
          const double root = std::sqrt(disc);
          for (const double s : {(-qb - root) / (2 * qa), (-qb + root) / (2 * qa)}) {
            if (s >= 0 && s <= 1) corners.push_back(Lerp(u, v, s));
          }
        }
      }
    }
    if (corners.empty()) {
      Rollback();
      return;
    }
    Box3 box{{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
              -std::numeric_limits<double>::infinity()},
             {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
              std::numeric_limits<double>::infinity()}};
    for (const Point3& c : corners) {
      box.lo = {std::max(box.lo.x, c.x - r), std::max(box.lo.y, c.y - r),
                std::max(box.lo.z, c.z - r)};
      box.hi = {std::min(box.hi.x, c.x + r), std::min(box.hi.y, c.y + r),
                std::min(box.hi.z, c.z + r)};
    }
    if (!(box.lo.x <= box.hi.x && box.lo.y <= box.hi.y && box.lo.z <= box.hi.z)) {
      Rollback();
      return;
    }
    const double reach2 = r * r * (1 - kEps) * (1 - kEps);
    for (int sample = 0; sample < kSiftSamples; ++sample) {
      const Point3 target{UniformReal(rng, box.lo.x, box.hi.x),
                          UniformReal(rng, box.lo.y, box.hi.y),
                          UniformReal(rng, box.lo.z, box.hi.z)};
      const auto projected = Project(target);
      if (!projected.has_value()) continue;
      const Point3 x = projected->first;
      // Variable: within the new disk's own radius r(x).
      const double rx = RadiusAt(projected->second, x);
      const double reach_x2 = variable ? rx * rx * (1 - kEps) * (1 - kEps) : reach2;
      const bool holds = std::all_of(corners.begin(), corners.end(), [&](const Point3& c) {
        return SquaredDistance(x, c) < reach_x2;
      });
      if (!holds || !Placeable(x, -1)) continue;
      Add(x, projected->second);
      Evaluate();
      Decide(attempt, Criterion::kFewerDisks);
      return;
    }
    Rollback();
  }

  // A void corner: of a few faces drawn, the triple point farthest from its centres.
  std::optional<Face> LargestVoidDrawn() {
    std::optional<Face> best;
    double best_d2 = -1;
    for (int k = 0; k < 32 && !(best.has_value() && k >= 8); ++k) {
      const std::vector<Face>& list = faces[UniformIndex(rng, faces.size())];
      if (list.empty()) continue;
      const Face& f = list[UniformIndex(rng, list.size())];
      double d2 = SquaredDistance(f.x, pos[static_cast<size_t>(f.key[0])]);
      if (variable) d2 /= Rad(f.key[0]) * Rad(f.key[0]);  // the largest over the radius
      if (d2 > best_d2) best_d2 = d2, best = f;
    }
    return best;
  }

  // A disk in a dense spot: of a few drawn, the one with the most neighbours within 1.5 r.
  int32_t DenseDiskDrawn() {
    int32_t best = -1;
    int best_count = -1;
    for (int k = 0; k < 64 && !(best >= 0 && k >= 6); ++k) {
      const auto i = static_cast<int32_t>(UniformIndex(rng, pos.size()));
      if (!alive[static_cast<size_t>(i)]) continue;
      int count = 0;
      const Point3 c = pos[static_cast<size_t>(i)];
      centres.ForEachNear(c, 1.5 * r, [&](int32_t j) {
        const double d2 = SquaredDistance(c, pos[static_cast<size_t>(j)]);
        const double near_at = variable ? 0.75 * (Rad(i) + Rad(j)) : 0;  // 1.5 r when uniform
        if (j != i && (variable ? d2 < near_at * near_at : d2 < 2.25 * r * r)) ++count;
      });
      if (count > best_count) best_count = count, best = i;
    }
    return best;
  }
};

SurfaceDensityTuner::SurfaceDensityTuner(std::unique_ptr<State> state) : state_(std::move(state)) {}
SurfaceDensityTuner::SurfaceDensityTuner(SurfaceDensityTuner&&) noexcept = default;
SurfaceDensityTuner& SurfaceDensityTuner::operator=(SurfaceDensityTuner&&) noexcept = default;
SurfaceDensityTuner::~SurfaceDensityTuner() = default;

absl::StatusOr<SurfaceDensityTuner> SurfaceDensityTuner::CreateWith(const SurfaceMesh& mesh,
                                                                    const SurfaceSizing* sizing,
                                                                    const SurfacePacking& packing,
                                                                    const TuningOptions& options,
                                                                    const RunControl& control) {
  if (!(options.target_density >= kSparsestDensity && options.target_density <= kDensestDensity)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("target_density must be in [%.17g, %.17g], got %.17g", kSparsestDensity,
                        kDensestDensity, options.target_density));
  }
  RETURN_IF_ERROR(CheckBudgets(options));
  RETURN_IF_ERROR(CheckSurfacePacking(mesh, packing, sizing));
  try {
    auto state = std::make_unique<State>(
        mesh, sizing != nullptr ? sizing->max_radius() : packing.radius, options, sizing);
    State& s = *state;
    RETURN_IF_ERROR(s.Build(packing, control));
    // One disk's worth of density (variable: a disk of the mean square radius).
    s.unit = s.variable ? (std::numbers::pi / 4) * s.square_sum /
                              static_cast<double>(s.alive_count) / mesh.area()
                        : (std::numbers::pi / 4) * s.r * s.r / mesh.area();
    s.up = s.Density() < options.target_density;
    if (s.up) {
      s.phases = {TuningPhase::kInjectVoidDiameter, TuningPhase::kInjectNeighborRepeller};
    } else {
      s.phases = {TuningPhase::kEjectVoidDiameter, TuningPhase::kEjectNeighborAttractor};
    }
    if (options.phase.has_value()) {
      const TuningPhase named = *options.phase;
      const bool injection = named == TuningPhase::kInjectVoidDiameter ||
                             named == TuningPhase::kInjectNeighborRepeller ||
                             named == TuningPhase::kInjectCrystalGrowth;
      if (injection != s.up) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "the phase %s the density, but the target %.6g is %s the packing's %.6g",
            injection ? "raises" : "lowers", options.target_density, s.up ? "above" : "below",
            s.Density()));
      }
      if (std::find(s.phases.begin(), s.phases.end(), named) == s.phases.end()) {
        return absl::UnimplementedError(
            "crystal growth is not carried to surfaces: on surfaces inject_void_diameter, "
            "inject_neighbor_repeller, eject_void_diameter and eject_neighbor_attractor are "
            "served");
      }
      s.phases = {named};
    }
    s.EnterStage();
    SurfaceDensityTuner tuner(std::move(state));
    tuner.progress_.phase = tuner.state_->phases.front();
    tuner.progress_.disk_count = tuner.state_->alive_count;
    tuner.progress_.density = tuner.state_->Density();
    return tuner;
  } catch (const std::bad_alloc&) {
    return absl::ResourceExhaustedError("out of memory while building the surface to tune");
  }
}

SurfacePacking SurfaceDensityTuner::packing() const { return state_->Packed(); }

TuningResult SurfaceDensityTuner::Finish(TuningStop stop) {
  State& s = *state_;
  SetRunFigures(s.alive_count, s.Density(), s.start, RunControl::Clock::now(), &progress_);
  return TuningResult{stop, progress_};
}

absl::StatusOr<std::optional<TuningResult>> SurfaceDensityTuner::Run(
    const RunControl& control, RunControl::Clock::time_point slice_end) {
  State& s = *state_;
  const auto now = RunControl::Clock::now;
  try {
    if (!s.started) {
      s.started = true;
      s.start = now();
    }
    const TuningOptions& o = s.options;
    for (int64_t k = 0;; ++k) {
      const double density = s.Density();
      if (s.up ? density >= o.target_density - s.unit : density <= o.target_density + s.unit) {
        return Finish(TuningStop::kTargetReached);
      }
      RunControl::Clock::time_point t;
      const RunCheck check = CheckBeforeAttempt(o, progress_, control, s.start, slice_end, k,
                                                /*look_at_clock=*/true, &t);
      if (check == RunCheck::kSliceEnded)
        return EndSlice(s.alive_count, density, s.start, t, &progress_);
      if (check != RunCheck::kGoOn) return Finish(StopFor<TuningStop>(check));
      if (s.stage >= s.phases.size()) return Finish(TuningStop::kSaturated);
      const TuningPhase phase = s.phases[s.stage];
      progress_.phase = phase;
      PhaseAttempt attempt;
      switch (phase) {
        case TuningPhase::kInjectVoidDiameter: {
          const std::optional<Face> face = s.LargestVoidDrawn();
          if (face.has_value()) s.Inject(*face, &attempt, SurfaceLive::Criterion::kMoreDisks);
          break;
        }
        case TuningPhase::kInjectNeighborRepeller: {
          const int32_t p = s.LooseDiskDrawn();
          if (p >= 0) s.Repel(p, &attempt);
          break;
        }
        case TuningPhase::kEjectVoidDiameter: {
          const auto a = static_cast<int32_t>(UniformIndex(s.rng, s.pos.size()));
          if (s.alive[static_cast<size_t>(a)]) s.Sift(a, &attempt);
          break;
        }
        case TuningPhase::kEjectNeighborAttractor: {
          const int32_t p = s.DenseDiskDrawn();
          if (p >= 0) s.Eject(p, &attempt, SurfaceLive::Criterion::kFewerDisks);
          break;
        }
        default:
          return Finish(TuningStop::kSaturated);  // not reached: Create refuses the others
      }
      progress_ += attempt;
      // Moving between phases by DensityTuner's stall rule: a phase that moves fewer than
      // max(1, stall_progress_per_disk N) disks towards the target over its window of
      // max(stall_window_min, stall_window_per_disk N) attempts has stalled, and the next one runs
      // (saturated after the last). The plane's yield hand-over is not used: on surfaces
      // void-diameter ejection goes lower than neighbour-attractor ejection (0.42 against 0.455
      // on an icosphere and a torus), and handing over at its plane's yield stops it short.
      const int direction = s.up ? 1 : -1;
      const auto window_for = [&](int64_t disks, double per_disk) {
        return std::max<int64_t>(o.stall_window_min,
                                 static_cast<int64_t>(per_disk * static_cast<double>(disks)));
      };
      ++s.window_attempts;
      if (s.window_attempts >= window_for(s.window_start_disks, o.stall_window_per_disk)) {
        const double needed =
            std::max(1.0, o.stall_progress_per_disk * static_cast<double>(s.window_start_disks));
        if (static_cast<double>(direction * (s.alive_count - s.window_start_disks)) < needed) {
          if (++s.stage >= s.phases.size()) return Finish(TuningStop::kSaturated);
          s.EnterStage();
        } else {
          s.window_attempts = 0;
          s.window_start_disks = s.alive_count;
        }
      }
    }
  } catch (const std::bad_alloc&) {
    return absl::ResourceExhaustedError("out of memory while tuning the surface");
  }
}

absl::StatusOr<TuningResult> SurfaceDensityTuner::RunToStop(const RunControl& control) {
  return RunSlicesToStop<TuningResult>(
      [&](RunControl::Clock::time_point end) { return Run(control, end); });
}

}  // namespace disktune

#include "server/engine/packing/restricted_voronoi.h"

#include <algorithm>
#include <limits>
#include <tuple>
#include <utility>

namespace disktune {
namespace {

// The input edge (lo << 32 | hi of its vertex indices) of side e of triangle f.
uint64_t EdgeKey(const MeshTriangle& f, int e) {
  const auto lo = static_cast<uint64_t>(std::min(f[e], f[(e + 1) % 3]));
  const auto hi = static_cast<uint64_t>(std::max(f[e], f[(e + 1) % 3]));
  return (lo << 32) | hi;
}

// Which side of `f` (e: from vertex e to e + 1) the segment a-b of a cell lies along: the one
// both ends are nearest to.
int SideAlong(const SurfaceMesh& mesh, const MeshTriangle& f, Point3 a, Point3 b) {
  int best = 0;
  double best_distance = std::numeric_limits<double>::infinity();
  for (int e = 0; e < 3; ++e) {
    const Point3 s = mesh.vertices()[static_cast<size_t>(f[e])];
    const Point3 u = mesh.vertices()[static_cast<size_t>(f[(e + 1) % 3])];
    const double length = Length(u - s);
    const double d = std::max(Length(Cross(a - s, u - s)), Length(Cross(b - s, u - s))) / length;
    if (d < best_distance) best_distance = d, best = e;
  }
  return best;
}

// The part of the convex polygon `in` (in one plane) where Dot(x, n) <= offset; the new edge
// along the plane gets `wall`, the others keep theirs (Sutherland-Hodgman with edge labels).
void ClipByHalfSpace(const std::vector<CellVertex>& in, Vector3 n, double offset, int32_t wall,
                     std::vector<CellVertex>* out) {
  out->clear();
  const size_t k = in.size();
  for (size_t i = 0; i < k; ++i) {
    const CellVertex& a = in[i];
    const CellVertex& b = in[(i + 1) % k];
    const double fa = Dot(a.p - Point3{}, n) - offset;
    const double fb = Dot(b.p - Point3{}, n) - offset;
    if (fa <= 0) out->push_back(a);
    if (fa <= 0 && fb > 0) {
      // Leaving: the crossing starts the edge along the plane.
      if (fa < 0)
        out->push_back({Lerp(a.p, b.p, fa / (fa - fb)), wall});
      else
        out->back().wall = wall;
    } else if (fa > 0 && fb < 0) {
      // Entering: the crossing starts the rest of a's edge.
      out->push_back({Lerp(a.p, b.p, fa / (fa - fb)), a.wall});
    }
  }
}

}  // namespace

RestrictedVoronoi::RestrictedVoronoi(const SurfaceMesh& mesh, const SurfacePacking& packing)
    : mesh_(mesh), packing_(packing), r_(packing.max_radius()), grid_(r_) {
  const std::vector<Point3>& p = packing.centres;
  // Uniform: 4 r. Variable: where a cell is within 2 R of its centre (R the largest radius), a
  // centre q whose power there is smaller has |x - q|^2 < 4 R^2 + r_q^2 - r_i^2 < 5 R^2, so q is
  // within (2 + sqrt 5) R < 4.25 R of the centre.
  const double reach = packing.variable() ? 4.25 * r_ : 4 * r_;
  for (size_t i = 0; i < p.size(); ++i) grid_.Insert(static_cast<int32_t>(i), p[i]);
  first_.assign(p.size() + 1, 0);
  std::vector<std::pair<double, int32_t>> near;
  for (size_t i = 0; i < p.size(); ++i) {
    near.clear();
    grid_.ForEachNear(p[i], reach, [&](int32_t j) {
      if (static_cast<size_t>(j) == i) return;
      const double d2 = SquaredDistance(p[i], p[static_cast<size_t>(j)]);
      if (d2 <= reach * reach) near.emplace_back(d2, j);
    });
    std::sort(near.begin(), near.end());
    for (const auto& entry : near) ids_.push_back(entry.second);
    first_[i + 1] = static_cast<int64_t>(ids_.size());
  }
}

absl::Status RestrictedVoronoi::ForEachCell(
    const RunControl& control, const std::vector<std::vector<int32_t>>* excluded,
    absl::FunctionRef<void(int64_t t, int32_t i, const std::vector<CellVertex>& cell)> visit)
    const {
  const std::vector<Point3>& p = packing_.centres;
  const double r = r_;
  const bool variable = packing_.variable();
  std::vector<int32_t> candidates;
  std::vector<CellVertex> cell, clipped;
  for (int64_t t = 0; t < mesh_.triangle_count(); ++t) {
    if (control.ShouldStopAt(t)) return control.StopStatus();
    const Triangle3 tri = mesh_.triangle(t);
    const Box3 box = tri.Bounds();
    const Point3 mid = Midpoint(box.lo, box.hi);
    const double half =
        0.5 * std::max({box.hi.x - box.lo.x, box.hi.y - box.lo.y, box.hi.z - box.lo.z});
    const std::vector<int32_t>* left_out =
        excluded != nullptr && !(*excluded)[static_cast<size_t>(t)].empty()
            ? &(*excluded)[static_cast<size_t>(t)]
            : nullptr;
    const auto is_left_out = [&](int32_t i) {
      return left_out != nullptr &&
             std::find(left_out->begin(), left_out->end(), i) != left_out->end();
    };
    candidates.clear();
    grid_.ForEachNear(mid, half + 2 * r, [&](int32_t i) {
      if (is_left_out(i)) return;
      const Point3 c = p[static_cast<size_t>(i)];
      if (SquaredDistance(c, ClosestPointOnTriangle(c, tri)) <= 4 * r * r) candidates.push_back(i);
    });
    if (candidates.empty()) {
      cell = {{tri.a, kTriangleEdge}, {tri.b, kTriangleEdge}, {tri.c, kTriangleEdge}};
      visit(t, -1, cell);
      continue;
    }
    for (const int32_t i : candidates) {
      const Point3 c = p[static_cast<size_t>(i)];
      // Variable: the radical plane with q lies (d^2 + r_i^2 - r_q^2) / (2 d) from c, at least
      // (d^2 - w) / (2 d) with w = R^2 - r_i^2 (0 when uniform), which grows with d.
      const double ri2 =
          variable ? packing_.radii[static_cast<size_t>(i)] * packing_.radii[static_cast<size_t>(i)]
                   : 0;
      const double w = variable ? std::max(r * r - ri2, 0.0) : 0;
      cell = {{tri.a, kTriangleEdge}, {tri.b, kTriangleEdge}, {tri.c, kTriangleEdge}};
      double reach2 = 0;  // the cell's largest squared distance from c
      for (const CellVertex& v : cell) reach2 = std::max(reach2, SquaredDistance(v.p, c));
      for (const int32_t j : neighbours(static_cast<size_t>(i))) {
        if (cell.empty()) break;
        const Point3 q = p[static_cast<size_t>(j)];
        // Past the cell's reach the plane with q, and every farther one, cuts nothing.
        if (PowerPlaneBeyondReach(SquaredDistance(c, q), w, reach2)) break;
        if (is_left_out(j)) continue;
        const double rj = variable ? packing_.radii[static_cast<size_t>(j)] : 0;
        const double offset = PowerPlaneOffset(c, ri2, q, rj * rj);
        ClipByHalfSpace(cell, q - c, offset, j, &clipped);
        cell.swap(clipped);
        reach2 = 0;
        for (const CellVertex& v : cell) reach2 = std::max(reach2, SquaredDistance(v.p, c));
      }
      visit(t, i, cell);
    }
  }
  return absl::OkStatus();
}

void CellPieces::Clear() {
  pieces_.clear();
  spans_.clear();
  parent_.clear();
  detached_.clear();
  reached_.clear();
}

void CellPieces::Add(int64_t t, int32_t i, const std::vector<CellVertex>& cell) {
  if (cell.size() < 3) return;
  const MeshTriangle& f = mesh_.triangles()[static_cast<size_t>(t)];
  const auto piece = static_cast<int32_t>(pieces_.size());
  pieces_.emplace_back(t, i);
  parent_.push_back(piece);
  for (size_t k = 0; k < cell.size(); ++k) {
    if (cell[k].wall != kTriangleEdge) continue;
    const Point3 a = cell[k].p, b = cell[(k + 1) % cell.size()].p;
    const int e = SideAlong(mesh_, f, a, b);
    const Point3 s = mesh_.vertices()[static_cast<size_t>(std::min(f[e], f[(e + 1) % 3]))];
    const Point3 u = mesh_.vertices()[static_cast<size_t>(std::max(f[e], f[(e + 1) % 3]))];
    const Vector3 along = u - s;
    const double sa = Dot(a - s, along) / SquaredLength(along);
    const double sb = Dot(b - s, along) / SquaredLength(along);
    spans_.push_back({EdgeKey(f, e), i, std::min(sa, sb), std::max(sa, sb), piece});
  }
}

int32_t CellPieces::Find(int32_t x) {
  while (parent_[static_cast<size_t>(x)] != x) {
    parent_[static_cast<size_t>(x)] = parent_[static_cast<size_t>(parent_[static_cast<size_t>(x)])];
    x = parent_[static_cast<size_t>(x)];
  }
  return x;
}

void CellPieces::Resolve(absl::FunctionRef<int64_t(int32_t)> home) {
  // Pieces of one centre meet across an input edge where their spans on it overlap.
  std::sort(spans_.begin(), spans_.end(), [](const EdgeSpan& x, const EdgeSpan& y) {
    return std::tie(x.edge, x.i, x.lo) < std::tie(y.edge, y.i, y.lo);
  });
  for (size_t a = 0; a < spans_.size();) {
    size_t b = a;
    while (b < spans_.size() && spans_[b].edge == spans_[a].edge && spans_[b].i == spans_[a].i) {
      ++b;
    }
    for (size_t x = a; x < b; ++x) {
      for (size_t y = x + 1; y < b; ++y) {
        if (std::min(spans_[x].hi, spans_[y].hi) - std::max(spans_[x].lo, spans_[y].lo) > -1e-9) {
          parent_[static_cast<size_t>(Find(spans_[x].piece))] = Find(spans_[y].piece);
        }
      }
    }
    a = b;
  }
  // Each centre keeps the component of the piece on its own triangle.
  absl::flat_hash_map<int32_t, int32_t> kept;
  for (size_t k = 0; k < pieces_.size(); ++k) {
    const auto [t, i] = pieces_[k];
    if (t == home(i)) kept[i] = Find(static_cast<int32_t>(k));
  }
  detached_.clear();
  for (size_t k = 0; k < pieces_.size(); ++k) {
    const auto it = kept.find(pieces_[k].second);
    if (it != kept.end() && Find(static_cast<int32_t>(k)) != it->second) {
      detached_.push_back(pieces_[k]);
    }
  }
  std::sort(detached_.begin(), detached_.end());
  reached_.clear();
  for (const EdgeSpan& span : spans_) {
    const auto it = kept.find(span.i);
    if (it != kept.end() && Find(span.piece) == it->second)
      reached_.emplace_back(span.edge, span.i);
  }
  std::sort(reached_.begin(), reached_.end());
  reached_.erase(std::unique(reached_.begin(), reached_.end()), reached_.end());
}

bool CellPieces::Reaches(int32_t i, int64_t t) const {
  const MeshTriangle& f = mesh_.triangles()[static_cast<size_t>(t)];
  for (int e = 0; e < 3; ++e) {
    if (std::binary_search(reached_.begin(), reached_.end(), std::pair{EdgeKey(f, e), i})) {
      return true;
    }
  }
  return false;
}

}  // namespace disktune

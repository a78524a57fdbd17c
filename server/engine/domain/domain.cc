#include "server/engine/domain/domain.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "server/engine/domain/wkt_reader.h"

namespace disktune {
namespace {

// The same cap as the WKT reader: beyond it validation and indexing cost too much memory.
constexpr size_t kMaxVertices = 1'000'000;
// Larger coordinates overflow the squared quantities used in the predicates.
constexpr double kMaxCoordinate = kMaxLength;
// Relative tolerance of Contains() for points on the boundary (header contract).
constexpr double kBoundaryTolerance = kRoundOff;

std::string FormatPoint(Point2 p) {
  char buffer[80];
  std::snprintf(buffer, sizeof(buffer), "(%.10g, %.10g)", p.x, p.y);
  return buffer;
}

double Orient(Point2 a, Point2 b, Point2 c) { return Cross(b - a, c - a); }

// c on the closed segment ab, given that the three are collinear.
bool WithinSegmentBox(Point2 a, Point2 b, Point2 c) {
  return std::min(a.x, b.x) <= c.x && c.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= c.y &&
         c.y <= std::max(a.y, b.y);
}

// Whether the closed segments ab and cd share a point; `where` receives one such point.
bool SegmentsMeet(Point2 a, Point2 b, Point2 c, Point2 d, Point2* where) {
  if (std::max(a.x, b.x) < std::min(c.x, d.x) || std::max(c.x, d.x) < std::min(a.x, b.x) ||
      std::max(a.y, b.y) < std::min(c.y, d.y) || std::max(c.y, d.y) < std::min(a.y, b.y)) {
    return false;
  }
  const double o1 = Orient(a, b, c);
  const double o2 = Orient(a, b, d);
  const double o3 = Orient(c, d, a);
  const double o4 = Orient(c, d, b);
  if (((o1 > 0 && o2 < 0) || (o1 < 0 && o2 > 0)) && ((o3 > 0 && o4 < 0) || (o3 < 0 && o4 > 0))) {
    const double t = o3 / (o3 - o4);
    *where = a + t * (b - a);
    return true;
  }
  if (o1 == 0 && WithinSegmentBox(a, b, c)) return *where = c, true;
  if (o2 == 0 && WithinSegmentBox(a, b, d)) return *where = d, true;
  if (o3 == 0 && WithinSegmentBox(c, d, a)) return *where = a, true;
  if (o4 == 0 && WithinSegmentBox(c, d, b)) return *where = b, true;
  return false;
}

// Liang-Barsky clipping of segment ab to the closed box; false when they do not meet.
bool ClipSegment(const Segment2& s, const Box2& box, Point2* q0, Point2* q1) {
  const double dx = s.b.x - s.a.x;
  const double dy = s.b.y - s.a.y;
  double t0 = 0;
  double t1 = 1;
  // Keeps the parameter range where p * t <= q.
  auto clip = [&t0, &t1](double p, double q) {
    if (p == 0) return q >= 0;
    const double r = q / p;
    if (p < 0) {
      if (r > t1) return false;
      t0 = std::max(t0, r);
    } else {
      if (r < t0) return false;
      t1 = std::min(t1, r);
    }
    return true;
  };
  if (!clip(-dx, s.a.x - box.lo.x) || !clip(dx, box.hi.x - s.a.x) || !clip(-dy, s.a.y - box.lo.y) ||
      !clip(dy, box.hi.y - s.a.y)) {
    return false;
  }
  auto clamp_to_box = [&box](Point2 p) {
    return Point2{std::clamp(p.x, box.lo.x, box.hi.x), std::clamp(p.y, box.lo.y, box.hi.y)};
  };
  *q0 = clamp_to_box(t0 == 0 ? s.a : Point2{s.a.x + t0 * dx, s.a.y + t0 * dy});
  *q1 = clamp_to_box(t1 == 1 ? s.b : Point2{s.a.x + t1 * dx, s.a.y + t1 * dy});
  return true;
}

// A regular grid of nx * ny cells over a box.
struct GridFrame {
  Point2 origin;
  double cw = 1, ch = 1;
  int nx = 1, ny = 1;
  int CellX(double x) const {
    const double u = std::floor((x - origin.x) / cw);
    return u < 0 ? 0 : (u >= nx ? nx - 1 : static_cast<int>(u));
  }
  int CellY(double y) const {
    const double u = std::floor((y - origin.y) / ch);
    return u < 0 ? 0 : (u >= ny ? ny - 1 : static_cast<int>(u));
  }
};

// Edge ids bucketed by the grid cells they (conservatively) meet, in CSR form.
struct EdgeBuckets {
  GridFrame frame;
  double pad = 0;               // how far beyond an edge a cell still lists it
  std::vector<uint32_t> start;  // nx * ny + 1 offsets into ids
  std::vector<uint32_t> ids;
};

// Calls fn(cell) for every cell within `pad` of the segment, row by row.
template <typename Fn>
void ForEachCell(const GridFrame& f, double pad, const Segment2& s, Fn fn) {
  const double ylo = std::min(s.a.y, s.b.y) - pad;
  const double yhi = std::max(s.a.y, s.b.y) + pad;
  const int j0 = f.CellY(ylo);
  const int j1 = f.CellY(yhi);
  const double dy = s.b.y - s.a.y;
  for (int j = j0; j <= j1; ++j) {
    double xlo, xhi;
    const double band_lo = std::max(ylo, f.origin.y + j * f.ch);
    const double band_hi = std::min(yhi, f.origin.y + (j + 1) * f.ch);
    if (std::abs(dy) <= 2 * pad) {
      xlo = std::min(s.a.x, s.b.x);
      xhi = std::max(s.a.x, s.b.x);
    } else {
      const double t0 = std::clamp((band_lo - s.a.y) / dy, 0.0, 1.0);
      const double t1 = std::clamp((band_hi - s.a.y) / dy, 0.0, 1.0);
      const double x0 = s.a.x + t0 * (s.b.x - s.a.x);
      const double x1 = s.a.x + t1 * (s.b.x - s.a.x);
      xlo = std::min(x0, x1);
      xhi = std::max(x0, x1);
    }
    const int i0 = f.CellX(xlo - pad);
    const int i1 = f.CellX(xhi + pad);
    for (int i = i0; i <= i1; ++i) fn(j * f.nx + i);
  }
}

EdgeBuckets BucketEdges(const std::vector<Segment2>& edges, const Box2& bbox, double tol) {
  EdgeBuckets b;
  const double size = std::max(bbox.width(), bbox.height());
  // A small, non-round margin keeps vertices off the outer grid lines.
  const double margin = 1.0e-7 * size * M_PI + 4 * tol;
  const double w = bbox.width() + 2 * margin;
  const double h = bbox.height() + 2 * margin;
  const double n = static_cast<double>(std::max<size_t>(edges.size(), 1));
  // About two cells per edge.
  const double target = std::min(2.0 * n, 4.0e6);
  // An edge is listed in about 1 + |dx| / cw + |dy| / ch cells, whose sum over the edges is least,
  // for a given cell count, when cw / ch = sum |dx| / sum |dy|. Square cells serve ordinary
  // boundaries; a strongly anisotropic one (a sawtooth of n thin teeth along a side: each square
  // cell would list about sqrt(n) teeth, and each tooth cross several cells) gets cells of that
  // shape.
  double travel = 0, travel_x = 0, travel_y = 0;
  for (const Segment2& s : edges) {
    travel += std::abs(s.b.x - s.a.x) + std::abs(s.b.y - s.a.y);
    travel_x += std::abs(s.b.x - s.a.x);
    travel_y += std::abs(s.b.y - s.a.y);
  }
  constexpr double kSquareUpTo = 8;  // the anisotropy still served by square cells
  double cw, ch;
  if (travel_x > kSquareUpTo * travel_y || travel_y > kSquareUpTo * travel_x) {
    const double aspect = std::clamp(travel_x / travel_y, 1e-6, 1e6);
    cw = std::sqrt(w * h * aspect / target);
    ch = std::sqrt(w * h / (aspect * target));
    // Long edges would be listed in many cells: coarsen so that the lists stay O(n).
    const double listed = travel_x / cw + travel_y / ch;
    if (listed > 16 * n) cw *= listed / (16 * n), ch *= listed / (16 * n);
  } else {
    double cell = std::sqrt(w * h / target);
    // As above, for square cells.
    if (travel / cell > 16 * n) cell = travel / (16 * n);
    cw = ch = cell;
  }
  GridFrame& f = b.frame;
  f.origin = {bbox.lo.x - margin, bbox.lo.y - margin};
  f.nx = static_cast<int>(std::clamp(std::ceil(w / cw), 1.0, target));
  f.ny = static_cast<int>(std::clamp(std::ceil(h / ch), 1.0, target));
  f.cw = w / f.nx;
  f.ch = h / f.ny;
  b.pad = kBoxPad * std::max(f.cw, f.ch) + 2 * tol;
  const size_t cells = static_cast<size_t>(f.nx) * f.ny;
  b.start.assign(cells + 1, 0);
  for (const Segment2& s : edges) ForEachCell(f, b.pad, s, [&b](int c) { ++b.start[c + 1]; });
  for (size_t c = 0; c < cells; ++c) b.start[c + 1] += b.start[c];
  b.ids.resize(b.start[cells]);
  std::vector<uint32_t> fill(b.start.begin(), b.start.end() - 1);
  for (uint32_t e = 0; e < edges.size(); ++e) {
    ForEachCell(f, b.pad, edges[e], [&](int c) { b.ids[fill[c]++] = e; });
  }
  return b;
}

// The x of the crossing of segment s with the horizontal line at height y, for a segment with
// (a.y > y) != (b.y > y) (the half-open rule that makes ray casting consistent at vertices).
// Clamped to the segment's x range, so that round-off never puts the crossing on the far side of
// a vertical line that both endpoints are on one side of (Contains relies on it).
double CrossingX(const Segment2& s, double y) {
  const double x = s.a.x + (y - s.a.y) * (s.b.x - s.a.x) / (s.b.y - s.a.y);
  return std::clamp(x, std::min(s.a.x, s.b.x), std::max(s.a.x, s.b.x));
}

// The same for the vertical line at x, for a segment with (a.x > x) != (b.x > x).
double CrossingY(const Segment2& s, double x) {
  const double y = s.a.y + (x - s.a.x) * (s.b.y - s.a.y) / (s.b.x - s.a.x);
  return std::clamp(y, std::min(s.a.y, s.b.y), std::max(s.a.y, s.b.y));
}

bool Straddles(const Segment2& s, double y) { return (s.a.y > y) != (s.b.y > y); }
bool StraddlesVertical(const Segment2& s, double x) { return (s.a.x > x) != (s.b.x > x); }

// Per-ring signed area (shoelace around the first vertex, for precision).
double SignedArea(const Ring& ring) {
  double twice = 0;
  const Point2 o = ring[0];
  for (size_t k = 1; k + 1 < ring.size(); ++k) twice += Cross(ring[k] - o, ring[k + 1] - o);
  return 0.5 * twice;
}

std::string RingName(size_t polygon, size_t ring) {
  return ring == 0 ? absl::StrCat("the outer ring of polygon ", polygon)
                   : absl::StrCat("hole ", ring, " of polygon ", polygon);
}

}  // namespace

struct Domain::EdgeIndex {
  GridFrame frame;
  Box2 reach;                      // bbox grown by the tolerance: outside it nothing is in D
  double tol = 0;                  // absolute boundary tolerance
  std::vector<uint32_t> start;     // CSR offsets per cell
  std::vector<Segment2> segments;  // the edges listed per cell, copied for locality
  std::vector<int32_t> ids;        // their indices into boundary_
  std::vector<uint8_t> status;     // per cell: 0 outside D, 1 inside D, 2 has edges
  // Per row j, the sorted x of every crossing of the boundary with the row's lower grid line
  // y = LineY(j) (CSR: line_start[j] .. line_start[j + 1] in line_x).
  std::vector<uint32_t> line_start;
  std::vector<double> line_x;

  int Cell(int i, int j) const { return j * frame.nx + i; }
  // Computed the same way wherever a line is used, so that every crossing agrees.
  double LineY(int j) const { return frame.origin.y + j * frame.ch; }

  // Point location by crossing parity along a path that never leaves p's cell but for a ray along
  // a grid line: from x = +infinity along the row's lower line to below p (the crossings there are
  // precomputed and sorted: a binary search), then up to p (only the cell's edges can cross it).
  // A ray along the whole row instead costs the row's edges per query, which for a long domain is
  // all of them (issue 9: quadratic sampling of jagged polygons). Vertices on the path follow the
  // half-open rules of Straddles / StraddlesVertical, i.e. the path is moved by infinitesimals
  // up and right; the corner's two crossings of one edge are derived from its single CrossingX,
  // so round-off cannot count the edge on both legs or on neither.
  bool Contains(Point2 p) const {
    if (!reach.Contains(p)) return false;
    const int i = frame.CellX(p.x);
    const int j = frame.CellY(p.y);
    const int c = Cell(i, j);
    if (status[c] != 2) return status[c] == 1;
    const double tol2 = tol * tol;
    const double y_line = LineY(j);
    const double* xs = line_x.data() + line_start[j];
    const double* xs_end = line_x.data() + line_start[j + 1];
    bool inside = ((xs_end - std::upper_bound(xs, xs_end, p.x)) & 1) != 0;
    for (uint32_t k = start[c]; k < start[c + 1]; ++k) {
      const Segment2& s = segments[k];
      // Within the tolerance of the boundary: in D (closed), and the parity below is then moot.
      if (SquaredDistanceToSegment(p, s) <= tol2) return true;
      if (!StraddlesVertical(s, p.x)) continue;
      // Whether s crosses the vertical x = p.x above the line: for an edge that also crosses the
      // line, from which side of p.x it does (with the sign of its slope), exactly as counted by
      // the sorted crossings.
      bool above_line;
      if (Straddles(s, y_line)) {
        const bool right = CrossingX(s, y_line) > p.x;
        const bool falling = (s.b.x < s.a.x) != (s.b.y < s.a.y);  // no product to underflow
        above_line = right == falling;
      } else {
        above_line = s.a.y > y_line;
      }
      const bool above_p = CrossingY(s, p.x) > p.y;
      if (above_line != above_p) inside = !inside;
    }
    return inside;
  }
};

Domain::~Domain() = default;

absl::StatusOr<Domain> Domain::PeriodicSquare(double side) {
  if (!std::isfinite(side) || side <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("periodic square side ", side, " must be finite and > 0"));
  }
  if (side < kMinLength || side > kMaxLength) {
    return absl::InvalidArgumentError(absl::StrCat(
        "periodic square side ", side, " must lie in [", kMinLength, ", ", kMaxLength,
        "]: squared distances at that scale would underflow or overflow; rescale the problem"));
  }
  Domain d;
  d.periodic_ = true;
  d.side_ = side;
  d.half_side_ = side / 2;
  d.area_ = side * side;
  d.bbox_ = Box2{{0, 0}, {side, side}};
  return d;
}

absl::StatusOr<Domain> Domain::Polygonal(MultiPolygon polygons) {
  if (polygons.empty()) {
    return absl::InvalidArgumentError("empty geometry: the domain needs at least one polygon");
  }
  size_t total = 0;
  for (size_t p = 0; p < polygons.size(); ++p) {
    if (polygons[p].rings.empty()) {
      return absl::InvalidArgumentError(absl::StrCat("polygon ", p, " has no rings"));
    }
    for (const Ring& ring : polygons[p].rings) total += ring.size();
  }
  if (total > kMaxVertices) {
    return absl::InvalidArgumentError(absl::StrCat("the domain has ", total,
                                                   " vertices, more than the limit ", kMaxVertices,
                                                   "; simplify the polygon"));
  }

  // Per ring: finiteness, duplicate removal, vertex count, area, orientation.
  double area = 0;
  std::string zero_area_ring;
  for (size_t p = 0; p < polygons.size(); ++p) {
    for (size_t r = 0; r < polygons[p].rings.size(); ++r) {
      Ring& ring = polygons[p].rings[r];
      for (size_t k = 0; k < ring.size(); ++k) {
        const Point2 v = ring[k];
        if (!std::isfinite(v.x) || !std::isfinite(v.y) || std::abs(v.x) > kMaxCoordinate ||
            std::abs(v.y) > kMaxCoordinate) {
          return absl::InvalidArgumentError(
              absl::StrCat("vertex ", k, " of ", RingName(p, r), " is ", FormatPoint(v),
                           ": coordinates must be finite and at most 1e100 in magnitude"));
        }
      }
      // Consecutive duplicates (the WKT closing vertex among them) carry no edge.
      ring.erase(std::unique(ring.begin(), ring.end()), ring.end());
      while (ring.size() > 1 && ring.back() == ring.front()) ring.pop_back();
      if (ring.size() < 3) {
        return absl::InvalidArgumentError(absl::StrCat(
            RingName(p, r), " has ", ring.size(), " distinct vertices; a ring needs at least 3"));
      }
      double ext = 0;
      size_t far = 0;
      for (size_t k = 0; k < ring.size(); ++k) {
        ext = std::max({ext, std::abs(ring[k].x - ring[0].x), std::abs(ring[k].y - ring[0].y)});
        if (disktune::SquaredDistance(ring[k], ring[0]) >
            disktune::SquaredDistance(ring[far], ring[0]))
          far = k;
      }
      // All vertices on one line: no area, whatever the order.
      bool collinear = true;
      for (const Point2& v : ring) {
        collinear =
            collinear && std::abs(Orient(ring[0], ring[far], v)) <= kCollinearSlack * ext * ext;
      }
      if (collinear) {
        return absl::InvalidArgumentError(
            absl::StrCat(RingName(p, r),
                         " has zero area (its vertices are collinear); rings must enclose area"));
      }
      const double a = SignedArea(ring);
      // A near-zero area with non-collinear vertices means a self-intersecting ring (a
      // symmetric bow-tie): the crossing found below is reported first.
      if (std::abs(a) <= kZeroAreaSlack * ext * ext && zero_area_ring.empty()) {
        zero_area_ring = RingName(p, r);
      }
      // Outer rings counter-clockwise, holes clockwise; the area is taken in the final order
      // so that it does not depend on how the input was written.
      if ((r == 0) != (a > 0)) std::reverse(ring.begin(), ring.end());
      const double final_area = std::abs(SignedArea(ring));
      area += r == 0 ? final_area : -final_area;
    }
  }

  Domain d;
  d.bbox_ = Box2{polygons[0].rings[0][0], polygons[0].rings[0][0]};
  struct EdgeInfo {
    uint32_t polygon, ring, ring_id, index, ring_size;
  };
  std::vector<EdgeInfo> info;
  info.reserve(total);
  d.boundary_.reserve(total);
  uint32_t ring_id = 0;
  std::vector<std::pair<uint32_t, uint32_t>> ring_names;  // ring id -> (polygon, ring)
  for (size_t p = 0; p < polygons.size(); ++p) {
    for (size_t r = 0; r < polygons[p].rings.size(); ++r, ++ring_id) {
      const Ring& ring = polygons[p].rings[r];
      ring_names.emplace_back(p, r);
      for (size_t k = 0; k < ring.size(); ++k) {
        const Point2 v = ring[k];
        d.bbox_.lo = {std::min(d.bbox_.lo.x, v.x), std::min(d.bbox_.lo.y, v.y)};
        d.bbox_.hi = {std::max(d.bbox_.hi.x, v.x), std::max(d.bbox_.hi.y, v.y)};
        d.boundary_.push_back({v, ring[(k + 1) % ring.size()]});
        info.push_back({static_cast<uint32_t>(p), static_cast<uint32_t>(r), ring_id,
                        static_cast<uint32_t>(k), static_cast<uint32_t>(ring.size())});
      }
    }
  }
  const double scale =
      std::max({d.bbox_.width(), d.bbox_.height(), std::abs(d.bbox_.lo.x), std::abs(d.bbox_.lo.y),
                std::abs(d.bbox_.hi.x), std::abs(d.bbox_.hi.y)});
  const double tol = kBoundaryTolerance * scale;
  EdgeBuckets buckets = BucketEdges(d.boundary_, d.bbox_, tol);
  const GridFrame& f = buckets.frame;

  // No two edges may meet except consecutive edges of a ring at their shared vertex. Only
  // pairs listed in a common cell can meet. The error of pair (u, v) of a cell's list, OK when
  // the pair is fine.
  const auto pair_error = [&](uint32_t u, uint32_t v) -> absl::Status {
    const uint32_t e1 = buckets.ids[u];
    const uint32_t e2 = buckets.ids[v];
    const EdgeInfo& i1 = info[e1];
    const EdgeInfo& i2 = info[e2];
    const Segment2& s1 = d.boundary_[e1];
    const Segment2& s2 = d.boundary_[e2];
    if (i1.ring_id == i2.ring_id) {
      const uint32_t n = i1.ring_size;
      const bool next12 = (i1.index + 1) % n == i2.index;
      const bool next21 = (i2.index + 1) % n == i1.index;
      if (next12 || next21) {
        // Consecutive edges (u, v), (v, w) overlap when w folds back onto uv. (In a
        // triangle every pair is consecutive; the collinear check covers it.)
        const Segment2& first = next12 ? s1 : s2;
        const Segment2& second = next12 ? s2 : s1;
        const Point2 u0 = first.a, v0 = first.b, w0 = second.b;
        if (Orient(u0, v0, w0) == 0 && Dot(u0 - v0, w0 - v0) > 0) {
          return absl::InvalidArgumentError(absl::StrCat(RingName(i1.polygon, i1.ring),
                                                         " folds back on itself at ",
                                                         FormatPoint(v0), " (a zero-angle spike)"));
        }
        return absl::OkStatus();
      }
    }
    Point2 where;
    if (!SegmentsMeet(s1.a, s1.b, s2.a, s2.b, &where)) return absl::OkStatus();
    if (i1.ring_id == i2.ring_id) {
      return absl::InvalidArgumentError(
          absl::StrCat(RingName(i1.polygon, i1.ring), " intersects itself at ", FormatPoint(where),
                       " (edges ", std::min(i1.index, i2.index), " and ",
                       std::max(i1.index, i2.index), "); rings must be simple"));
    }
    if (i1.polygon == i2.polygon) {
      return absl::InvalidArgumentError(
          absl::StrCat(RingName(i1.polygon, i1.ring), " and ", RingName(i2.polygon, i2.ring),
                       " meet at ", FormatPoint(where), "; rings may neither cross nor touch"));
    }
    return absl::InvalidArgumentError(
        absl::StrCat("polygons ", i1.polygon, " and ", i2.polygon, " meet at ", FormatPoint(where),
                     "; the polygons of a MULTIPOLYGON must be disjoint"));
  };
  // A cell of k edges has k^2 / 2 pairs: a dense cell (a jagged boundary, about sqrt(n) edges a
  // cell) is swept instead, along the axis where its edges are narrowest, testing only the pairs
  // whose extents overlap on it (sort and sweep). Both report the first bad pair in list order,
  // so the message names the same place.
  constexpr uint32_t kSweepAbove = 32;
  struct Extent {
    double lo, hi;
    uint32_t u;
  };
  std::vector<Extent> extents;
  const size_t cells = static_cast<size_t>(f.nx) * f.ny;
  for (size_t c = 0; c < cells; ++c) {
    const uint32_t begin = buckets.start[c], end = buckets.start[c + 1];
    if (end - begin <= kSweepAbove) {
      for (uint32_t u = begin; u < end; ++u) {
        for (uint32_t v = u + 1; v < end; ++v) {
          if (absl::Status error = pair_error(u, v); !error.ok()) return error;
        }
      }
      continue;
    }
    double width = 0, height = 0;
    for (uint32_t u = begin; u < end; ++u) {
      const Segment2& s = d.boundary_[buckets.ids[u]];
      width += std::abs(s.b.x - s.a.x);
      height += std::abs(s.b.y - s.a.y);
    }
    const bool along_x = width <= height;
    extents.clear();
    for (uint32_t u = begin; u < end; ++u) {
      const Segment2& s = d.boundary_[buckets.ids[u]];
      const double a = along_x ? s.a.x : s.a.y, b = along_x ? s.b.x : s.b.y;
      extents.push_back({std::min(a, b), std::max(a, b), u});
    }
    std::sort(extents.begin(), extents.end(),
              [](const Extent& a, const Extent& b) { return a.lo < b.lo; });
    std::pair<uint32_t, uint32_t> first_bad{end, end};
    absl::Status first_error;
    for (size_t a = 0; a < extents.size(); ++a) {
      for (size_t b = a + 1; b < extents.size() && extents[b].lo <= extents[a].hi; ++b) {
        const std::pair<uint32_t, uint32_t> pair = std::minmax(extents[a].u, extents[b].u);
        if (pair >= first_bad) continue;
        if (absl::Status error = pair_error(pair.first, pair.second); !error.ok()) {
          first_bad = pair;
          first_error = std::move(error);
        }
      }
    }
    if (!first_error.ok()) return first_error;
  }
  if (!zero_area_ring.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(zero_area_ring, " has zero area; rings must enclose area"));
  }

  // The rings are now disjoint simple curves: nesting follows from one vertex per ring. Cast a
  // ray from it and keep, per ring, the parity of crossings (odd: that ring encloses it).
  const uint32_t ring_count = ring_id;
  std::vector<uint8_t> parity(ring_count, 0);
  std::vector<uint8_t> seen(ring_count, 0);
  std::vector<uint32_t> touched;
  std::vector<uint32_t> first_edge(ring_count, 0);
  for (uint32_t e = info.size(); e-- > 0;) first_edge[info[e].ring_id] = e;
  auto enclosing_rings = [&](uint32_t rid) {
    for (uint32_t t : touched) parity[t] = seen[t] = 0;
    touched.clear();
    const Point2 p = d.boundary_[first_edge[rid]].a;
    const int j = f.CellY(p.y);
    for (int k = f.CellX(p.x); k < f.nx; ++k) {
      const int cell = j * f.nx + k;
      for (uint32_t u = buckets.start[cell]; u < buckets.start[cell + 1]; ++u) {
        const uint32_t e = buckets.ids[u];
        const uint32_t other = info[e].ring_id;
        if (other == rid) continue;
        const Segment2& s = d.boundary_[e];
        if (!Straddles(s, p.y)) continue;
        const double x = CrossingX(s, p.y);
        if (f.CellX(x) != k || x <= p.x) continue;
        if (!seen[other]) seen[other] = 1, touched.push_back(other);
        parity[other] ^= 1;
      }
    }
  };
  std::vector<uint32_t> outer_id(polygons.size());  // ring id of each outer ring
  for (size_t p = 0, id = 0; p < polygons.size(); id += polygons[p].rings.size(), ++p) {
    outer_id[p] = id;
  }
  for (uint32_t rid = 0; rid < ring_count; ++rid) {
    const auto [p, r] = ring_names[rid];
    enclosing_rings(rid);
    if (r > 0) {
      if (!parity[outer_id[p]]) {
        return absl::InvalidArgumentError(
            absl::StrCat(RingName(p, r), " lies outside its outer ring; holes must be inside it"));
      }
      for (size_t h = 1; h < polygons[p].rings.size(); ++h) {
        if (h != r && parity[outer_id[p] + h]) {
          return absl::InvalidArgumentError(absl::StrCat(
              RingName(p, r), " lies inside ", RingName(p, h), "; holes may not be nested"));
        }
      }
      continue;
    }
    // An outer ring may lie in another polygon only inside one of its holes.
    for (uint32_t t : touched) {
      if (!parity[t]) continue;
      const auto [q, qr] = ring_names[t];
      if (qr != 0) continue;
      int count = 0;
      for (size_t h = 0; h < polygons[q].rings.size(); ++h) count += parity[outer_id[q] + h];
      if (count % 2 == 1) {
        return absl::InvalidArgumentError(
            absl::StrCat("polygon ", p, " lies inside polygon ", q,
                         "; the polygons of a MULTIPOLYGON must be disjoint"));
      }
    }
  }

  // The query index: the same buckets, with segments copied per cell and each empty cell's
  // side of the boundary found by one sweep per row through the cell centres.
  auto index = std::make_shared<EdgeIndex>();
  index->frame = f;
  index->tol = tol;
  index->reach =
      Box2{{d.bbox_.lo.x - tol, d.bbox_.lo.y - tol}, {d.bbox_.hi.x + tol, d.bbox_.hi.y + tol}};
  index->start = buckets.start;
  index->segments.resize(buckets.ids.size());
  index->ids.assign(buckets.ids.begin(), buckets.ids.end());
  for (size_t k = 0; k < buckets.ids.size(); ++k) {
    index->segments[k] = d.boundary_[buckets.ids[k]];
  }
  // Each row's lower line: the crossings sorted, for Contains.
  index->line_start.assign(f.ny + 1, 0);
  const auto for_each_line = [&f, &index](const Segment2& s, auto fn) {
    const int j0 = std::max(0, f.CellY(std::min(s.a.y, s.b.y)) - 1);
    const int j1 = std::min(f.ny - 1, f.CellY(std::max(s.a.y, s.b.y)) + 1);
    for (int j = j0; j <= j1; ++j) {
      if (Straddles(s, index->LineY(j))) fn(j);
    }
  };
  for (const Segment2& s : d.boundary_) {
    for_each_line(s, [&index](int j) { ++index->line_start[j + 1]; });
  }
  for (int j = 0; j < f.ny; ++j) index->line_start[j + 1] += index->line_start[j];
  index->line_x.resize(index->line_start[f.ny]);
  {
    std::vector<uint32_t> fill(index->line_start.begin(), index->line_start.end() - 1);
    for (const Segment2& s : d.boundary_) {
      for_each_line(s, [&](int j) { index->line_x[fill[j]++] = CrossingX(s, index->LineY(j)); });
    }
    for (int j = 0; j < f.ny; ++j) {
      std::sort(index->line_x.begin() + index->line_start[j],
                index->line_x.begin() + index->line_start[j + 1]);
    }
  }
  index->status.assign(cells, 0);
  std::vector<double> xs;
  for (int j = 0; j < f.ny; ++j) {
    const double yc = f.origin.y + (j + 0.5) * f.ch;
    xs.clear();
    for (int k = 0; k < f.nx; ++k) {
      const int cell = j * f.nx + k;
      for (uint32_t u = buckets.start[cell]; u < buckets.start[cell + 1]; ++u) {
        const Segment2& s = d.boundary_[buckets.ids[u]];
        if (!Straddles(s, yc)) continue;
        const double x = CrossingX(s, yc);
        if (f.CellX(x) == k) xs.push_back(x);
      }
    }
    std::sort(xs.begin(), xs.end());
    size_t left = 0;  // crossings left of the current centre
    for (int k = 0; k < f.nx; ++k) {
      const int cell = j * f.nx + k;
      const double xc = f.origin.x + (k + 0.5) * f.cw;
      while (left < xs.size() && xs[left] < xc) ++left;
      index->status[cell] =
          buckets.start[cell] != buckets.start[cell + 1] ? 2 : ((xs.size() - left) % 2 == 1);
    }
  }
  d.index_ = std::move(index);
  d.area_ = area;
  d.polygons_ = std::move(polygons);
  return d;
}

absl::StatusOr<Domain> Domain::FromWkt(std::string_view wkt) {
  absl::StatusOr<MultiPolygon> polygons = ReadWkt(wkt);
  if (!polygons.ok()) return polygons.status();
  return Polygonal(*std::move(polygons));
}

std::vector<Point2> Domain::vertices() const {
  std::vector<Point2> out;
  for (const Polygon& polygon : polygons_) {
    for (const Ring& ring : polygon.rings) out.insert(out.end(), ring.begin(), ring.end());
  }
  return out;
}

bool Domain::Contains(Point2 p) const {
  if (periodic_) return p.x >= 0 && p.x < side_ && p.y >= 0 && p.y < side_;
  return index_ != nullptr && index_->Contains(p);
}

namespace {
// t mapped into [0, side): fmod keeps the error tiny, and a tiny negative value rounding
// up to exactly `side` is folded back to 0.
double WrapCoordinate(double t, double side) {
  double w = std::fmod(t, side);
  if (w < 0) w += side;
  if (w >= side) w = 0;
  return w;
}
}  // namespace

Point2 Domain::Wrap(Point2 p) const {
  if (!periodic_) return p;
  return {WrapCoordinate(p.x, side_), WrapCoordinate(p.y, side_)};
}

BoxRelation Domain::Classify(const Box2& box) const {
  if (periodic_) {
    // No boundary: every box meeting the square lies in D (modulo the period).
    return box.Intersects(bbox_) ? BoxRelation::kInside : BoxRelation::kOutside;
  }
  if (index_ == nullptr) return BoxRelation::kOutside;
  const EdgeIndex& index = *index_;
  if (!box.Intersects(index.reach)) return BoxRelation::kOutside;
  const GridFrame& f = index.frame;
  const int i0 = f.CellX(box.lo.x), i1 = f.CellX(box.hi.x);
  const int j0 = f.CellY(box.lo.y), j1 = f.CellY(box.hi.y);
  int empty_cell = -1;
  for (int j = j0; j <= j1; ++j) {
    for (int i = i0; i <= i1; ++i) {
      const int c = index.Cell(i, j);
      if (index.status[c] != 2) {
        empty_cell = c;
        continue;
      }
      for (uint32_t k = index.start[c]; k < index.start[c + 1]; ++k) {
        Point2 q0, q1;
        if (ClipSegment(index.segments[k], box, &q0, &q1)) return BoxRelation::kCrossesBoundary;
      }
    }
  }
  // The box meets no edge, so it lies wholly on one side.
  if (!(box.lo.x >= index.reach.lo.x && box.lo.y >= index.reach.lo.y &&
        box.hi.x <= index.reach.hi.x && box.hi.y <= index.reach.hi.y)) {
    return BoxRelation::kOutside;
  }
  if (empty_cell >= 0) {
    return index.status[empty_cell] == 1 ? BoxRelation::kInside : BoxRelation::kOutside;
  }
  const Point2 center{0.5 * (box.lo.x + box.hi.x), 0.5 * (box.lo.y + box.hi.y)};
  return index.Contains(center) ? BoxRelation::kInside : BoxRelation::kOutside;
}

void Domain::AppendClipVertices(const Box2& box, std::vector<Point2>* out) const {
  ForEachClipVertex(box, [out](Point2 v) {
    out->push_back(v);
    return true;
  });
}

bool Domain::ForEachClipVertex(const Box2& box, absl::FunctionRef<bool(Point2)> visit) const {
  const Point2 corners[4] = {box.lo, {box.hi.x, box.lo.y}, box.hi, {box.lo.x, box.hi.y}};
  if (periodic_) {
    for (const Point2& c : corners) {
      if (!visit(c)) return false;
    }
    return true;
  }
  if (index_ == nullptr) return true;
  const EdgeIndex& index = *index_;
  if (!box.Intersects(index.reach)) return true;
  for (const Point2& c : corners) {
    if (index.Contains(c) && !visit(c)) return false;
  }
  const GridFrame& f = index.frame;
  const int i0 = f.CellX(box.lo.x), i1 = f.CellX(box.hi.x);
  const int j0 = f.CellY(box.lo.y), j1 = f.CellY(box.hi.y);
  for (int j = j0; j <= j1; ++j) {
    for (int i = i0; i <= i1; ++i) {
      const int c = index.Cell(i, j);
      for (uint32_t k = index.start[c]; k < index.start[c + 1]; ++k) {
        Point2 q0, q1;
        if (!ClipSegment(index.segments[k], box, &q0, &q1)) continue;
        // Report a clipped edge once: in the cell holding its midpoint.
        if (i0 != i1 || j0 != j1) {
          const double mx = 0.5 * (q0.x + q1.x), my = 0.5 * (q0.y + q1.y);
          if (f.CellX(mx) != i || f.CellY(my) != j) continue;
        }
        if (!visit(q0) || !visit(q1)) return false;
      }
    }
  }
  return true;
}

void Domain::EdgesNear(const Box2& box, std::vector<int32_t>* edges) const {
  edges->clear();
  if (periodic_ || index_ == nullptr) return;
  const EdgeIndex& index = *index_;
  if (!box.Intersects(index.reach)) return;
  const GridFrame& f = index.frame;
  const int i0 = f.CellX(box.lo.x), i1 = f.CellX(box.hi.x);
  const int j0 = f.CellY(box.lo.y), j1 = f.CellY(box.hi.y);
  for (int j = j0; j <= j1; ++j) {
    for (int i = i0; i <= i1; ++i) {
      const int c = index.Cell(i, j);
      edges->insert(edges->end(), index.ids.begin() + index.start[c],
                    index.ids.begin() + index.start[c + 1]);
    }
  }
  std::sort(edges->begin(), edges->end());
  edges->erase(std::unique(edges->begin(), edges->end()), edges->end());
}

void Domain::EdgesWithin(Point2 p, double dist, std::vector<int32_t>* edges) const {
  EdgesNear({{p.x - dist, p.y - dist}, {p.x + dist, p.y + dist}}, edges);
  std::erase_if(*edges, [&](int32_t k) {
    return SquaredDistanceToSegment(p, boundary_[static_cast<size_t>(k)]) >= dist * dist;
  });
}

std::string Domain::ToString() const {
  if (periodic_) return absl::StrCat("periodic square of side ", side_);
  std::string out = "MULTIPOLYGON (";
  char buffer[64];
  for (size_t p = 0; p < polygons_.size(); ++p) {
    if (p > 0) out += ", ";
    out += "(";
    for (size_t r = 0; r < polygons_[p].rings.size(); ++r) {
      if (r > 0) out += ", ";
      out += "(";
      const Ring& ring = polygons_[p].rings[r];
      for (size_t k = 0; k <= ring.size(); ++k) {  // WKT repeats the first vertex
        const Point2 v = ring[k % ring.size()];
        std::snprintf(buffer, sizeof(buffer), "%s%.17g %.17g", k > 0 ? ", " : "", v.x, v.y);
        out += buffer;
      }
      out += ")";
    }
    out += ")";
  }
  out += ")";
  return out;
}

}  // namespace disktune

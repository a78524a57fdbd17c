#include "server/engine/packing/packing_verifier.h"

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Regular_triangulation_2.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <new>
#include <type_traits>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "server/engine/base/exception_status.h"
#include "server/engine/base/status_macros.h"
#include "server/engine/geometry/cgal_triangulations.h"

namespace disktune {
namespace {

using cgal::Kernel;
using Delaunay = CGAL::Delaunay_triangulation_2<Kernel>;
// Weights r_i^2: its dual is the power diagram of the disks.
using Regular = CGAL::Regular_triangulation_2<Kernel>;

constexpr double kInf = std::numeric_limits<double>::infinity();
// The ghost band on the torus is this many largest radii wide.
constexpr double kBandWidthInRadii = 2.5;

Point2 ToPoint2(const Kernel::Point_2& p) { return {p.x(), p.y()}; }
Point2 ToPoint2(const Kernel::Weighted_point_2& p) { return {p.x(), p.y()}; }
double WeightOf(const Kernel::Point_2&) { return 0; }
double WeightOf(const Kernel::Weighted_point_2& p) { return p.weight(); }

// The power of x with respect to a site (a plain Delaunay site has weight 0).
template <typename Site>
double PowerOf(Point2 x, const Site& s) {
  return SquaredDistance(x, ToPoint2(s)) - WeightOf(s);
}

template <typename T>
typename T::Point MakeSite(Point2 p, double r) {
  if constexpr (std::is_same_v<T, Regular>) {
    return Kernel::Weighted_point_2(Kernel::Point_2(p.x, p.y), r * r);
  } else {
    return Kernel::Point_2(p.x, p.y);
  }
}

template <typename T>
typename T::Vertex_handle NearestSite(const T& t, Point2 x, typename T::Face_handle hint) {
  if constexpr (std::is_same_v<T, Regular>) {
    return t.nearest_power_vertex(Kernel::Point_2(x.x, x.y));
  } else {
    return t.nearest_vertex(Kernel::Point_2(x.x, x.y), hint);
  }
}

template <typename T>
Point2 FaceCenter(const T& t, typename T::Face_handle f) {
  if constexpr (std::is_same_v<T, Regular>) {
    return ToPoint2(t.weighted_circumcenter(f));
  } else {
    return ToPoint2(t.circumcenter(f));
  }
}

// min_i |x - p_i| / r_i over all disks, exactly: disks beyond `reach` have a ratio above
// reach / r_max, so the search stops once the best found is no larger.
double RatioAt(const Packing& packing, Point2 x, double r_max) {
  const Box2& box = packing.domain().bounding_box();
  const double all = 2 * std::hypot(box.width(), box.height()) + 4 * r_max;
  double reach = 2 * r_max;
  for (;;) {
    double best = kInf;
    packing.ForEachWithin(x, reach, [&](int32_t j, Vector2 d) {
      best = std::min(best, Length(d) / packing.radius(j));
    });
    if (best <= reach / r_max || reach >= all) return best;
    reach *= 2;
  }
}

// Walks the segment [a, b] through the (power) cells of `t`, starting in the cell of `start`,
// which must contain a. Calls visit(x, s) at a, at every crossing of a cell edge (s being the
// site entered) and at b, s being a (power-)nearest site at x. Each step moves to a neighbour
// further along b - a, so the walk ends even under round-off.
template <typename T, typename F>
typename T::Vertex_handle WalkSegment(const T& t, Point2 a, Point2 b,
                                      typename T::Vertex_handle start, F&& visit) {
  const Vector2 d = b - a;
  typename T::Vertex_handle s = start;
  visit(a, s);
  if (SquaredLength(d) == 0) return s;
  double t_cur = 0;
  for (;;) {
    const Point2 x_cur = a + t_cur * d;
    const Point2 ps = ToPoint2(s->point());
    const double pow_s = PowerOf(x_cur, s->point());
    double t_next = kInf;
    typename T::Vertex_handle next;
    auto c = t.incident_vertices(s);
    if (c != nullptr) {
      const auto done = c;
      do {
        if (t.is_infinite(c)) continue;
        const double den = 2 * Dot(d, ToPoint2(c->point()) - ps);
        if (den <= 0) continue;  // the segment moves away from this neighbour's cell
        // pow_s - pow_n is linear in t along the segment; it vanishes at t_n.
        const double t_n = t_cur + (PowerOf(x_cur, c->point()) - pow_s) / den;
        if (t_n < t_next) t_next = t_n, next = c;
      } while (++c != done);
    }
    if (t_next >= 1) break;
    t_cur = std::max(t_cur, t_next);
    s = next;
    visit(a + t_cur * d, s);
  }
  visit(b, s);
  return s;
}

struct Gap {
  double ratio = -kInf;  // the largest min_i |x - p_i| / r_i over the candidates
  Point2 point;
  // The largest power of a candidate in the torus square, for the ghost-band check.
  double band_power = -kInf;
};

enum class Mode { kPolygon, kTorusBand, kTorusFull };

// Coverage figures over the candidates of guide section 4, with T = Delaunay (uniform radius)
// or Regular (variable radius).
template <typename T>
absl::StatusOr<Gap> Coverage(const Packing& packing, Mode mode, double r_max, double band,
                             const RunControl& control) {
  constexpr bool kRegular = std::is_same_v<T, Regular>;
  const Domain& domain = packing.domain();
  const int64_t n = packing.size();
  const double side = domain.side();
  constexpr bool uniform = !kRegular;
  const double r_uniform = packing.radius(0);

  T t;
  {
    std::vector<typename T::Point> sites;
    sites.reserve(mode == Mode::kTorusFull ? 9 * n : n + n / 8);
    for (int32_t i = 0; i < n; ++i) {
      const Point2 p = packing.center(i);
      const double r = packing.radius(i);
      if (mode == Mode::kPolygon) {
        sites.push_back(MakeSite<T>(p, r));
        continue;
      }
      // Copies shifted by -L, 0, +L in x and y; the band keeps those within `band` of the square.
      double dx[3], dy[3];
      int nx = 0, ny = 0;
      dx[nx++] = 0, dy[ny++] = 0;
      const bool full = mode == Mode::kTorusFull;
      if (full || p.x + side <= side + band) dx[nx++] = side;
      if (full || p.x - side >= -band) dx[nx++] = -side;
      if (full || p.y + side <= side + band) dy[ny++] = side;
      if (full || p.y - side >= -band) dy[ny++] = -side;
      for (int iy = 0; iy < ny; ++iy) {
        for (int ix = 0; ix < nx; ++ix)
          sites.push_back(MakeSite<T>({p.x + dx[ix], p.y + dy[iy]}, r));
      }
    }
    if (control.ShouldStop()) return control.StopStatus();
    t.insert(sites.begin(), sites.end());  // spatially sorted range insertion
  }
  if (control.ShouldStop()) return control.StopStatus();

  Gap gap;
  const auto consider = [&](double ratio, Point2 x) {
    if (ratio > gap.ratio) gap.ratio = ratio, gap.point = x;
  };
  // Margin that keeps Voronoi vertices on the square's edges despite round-off.
  const double slack = kEps * std::max(band, r_max);
  const auto in_square = [&](Point2 c) {
    return c.x >= -slack && c.x <= side + slack && c.y >= -slack && c.y <= side + slack;
  };

  // (a) Voronoi / power vertices in D.
  int64_t k = 0;
  if (t.dimension() == 2) {
    for (const auto f : t.finite_face_handles()) {
      if (control.ShouldStopAt(++k)) return control.StopStatus();
      const Point2 c = FaceCenter(t, f);
      const double power = PowerOf(c, f->vertex(0)->point());
      if (mode != Mode::kPolygon) {
        if (!in_square(c)) continue;
        gap.band_power = std::max(gap.band_power, power);
      }
      double bound;  // an upper bound of the ratio at c, exact when uniform
      if constexpr (uniform) {
        bound = std::sqrt(std::max(power, 0.0)) / r_uniform;
      } else {
        bound = kInf;
        for (int v = 0; v < 3; ++v) {
          const auto& s = f->vertex(v)->point();
          bound = std::min(bound, Distance(c, ToPoint2(s)) / std::sqrt(s.weight()));
        }
      }
      if (bound <= gap.ratio) continue;
      if (mode == Mode::kPolygon && !domain.Contains(c)) continue;
      const Point2 x = domain.Wrap(c);
      consider(uniform ? bound : RatioAt(packing, x, r_max), x);
    }
  }

  // (b) crossings of cell edges with the boundary, and (c) its vertices. On the torus the
  // square's edges are walked only to check that the band was wide enough.
  const auto visit = [&](Point2 x, typename T::Vertex_handle s) {
    const auto& site = s->point();
    if (mode != Mode::kPolygon) {
      gap.band_power = std::max(gap.band_power, PowerOf(x, site));
      return;
    }
    const double bound =
        Distance(x, ToPoint2(site)) / std::sqrt(uniform ? r_uniform * r_uniform : WeightOf(site));
    if (bound <= gap.ratio) return;
    consider(uniform ? bound : RatioAt(packing, x, r_max), x);
  };
  std::vector<Segment2> edges;
  if (mode == Mode::kPolygon) {
    edges = domain.boundary();
  } else if (mode == Mode::kTorusBand) {
    const Point2 q[4] = {{0, 0}, {side, 0}, {side, side}, {0, side}};
    for (int e = 0; e < 4; ++e) edges.push_back({q[e], q[(e + 1) % 4]});
  }
  typename T::Face_handle hint;
  Point2 last_end{kInf, kInf};
  typename T::Vertex_handle last_site;
  for (const Segment2& e : edges) {
    if (control.ShouldStopAt(++k)) return control.StopStatus();
    // Consecutive ring edges share an endpoint: reuse the site found there.
    const auto start = e.a == last_end ? last_site : NearestSite(t, e.a, hint);
    last_site = WalkSegment(t, e.a, e.b, start, visit);
    last_end = e.b;
    hint = last_site->face();
  }
  if (mode == Mode::kPolygon) {
    for (const Point2& v : domain.vertices()) consider(RatioAt(packing, v, r_max), v);
  }
  return gap;
}

// Pairs closer than 2 r_max, each once. The packing's grid (ForEachWithin) is the reference
// search, used for small grids; for speed, large packings are sorted into a contiguous copy with
// cells of side >= 2 r_max and scanned over half of each cell's 3x3 neighbourhood (the torus
// shift taken per cell, not per pair).
class PairScan {
 public:
  PairScan(const Packing& packing, double r_max) : packing_(packing), reach_(2 * r_max) {}

  // f(i, j, squared distance) for every pair closer than 2 r_max.
  template <typename F>
  void ForEachPair(F&& f) {
    const Domain& domain = packing_.domain();
    const Box2& box = domain.bounding_box();
    const int64_t n = packing_.size();
    // At most about 2 cells a disk, so a sparse packing does not pay for empty cells.
    double side = std::max(reach_, kTinyLength);
    while ((box.width() / side) * (box.height() / side) > 2.0 * static_cast<double>(n) + 16) {
      side *= 1.25;
    }
    const int nx = static_cast<int>(std::min(box.width() / side, 1e9));
    const int ny = static_cast<int>(std::min(box.height() / side, 1e9));
    if (nx < 3 || ny < 3) {
      // Too few cells for the sorted scan (it needs distinct neighbour cells).
      for (int32_t i = 0; i < n; ++i) {
        packing_.ForEachWithin(packing_.center(i), reach_, [&](int32_t j, Vector2 d) {
          if (j > i) f(i, j, SquaredLength(d));
        });
      }
      return;
    }
    const double cw = box.width() / nx, ch = box.height() / ny;
    const auto cell_of = [&](Point2 p) {
      const int x = std::clamp(static_cast<int>((p.x - box.lo.x) / cw), 0, nx - 1);
      const int y = std::clamp(static_cast<int>((p.y - box.lo.y) / ch), 0, ny - 1);
      return static_cast<size_t>(y) * nx + x;
    };
    // Counting sort of the disks by cell.
    std::vector<int32_t> start(static_cast<size_t>(nx) * ny + 1, 0);
    for (int32_t i = 0; i < n; ++i) ++start[cell_of(packing_.center(i)) + 1];
    for (size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
    std::vector<int32_t> order(n);
    std::vector<Point2> sorted(n);
    {
      std::vector<int32_t> fill(start.begin(), start.end() - 1);
      for (int32_t i = 0; i < n; ++i) {
        const int32_t k = fill[cell_of(packing_.center(i))]++;
        order[k] = i;
        sorted[k] = packing_.center(i);
      }
    }
    const double reach2 = reach_ * reach_;
    const bool periodic = domain.periodic();
    const double period = domain.side();
    // Half of the 3x3 neighbourhood: every pair of distinct neighbour cells is scanned once.
    constexpr int kOffsets[4][2] = {{1, 0}, {-1, 1}, {0, 1}, {1, 1}};
    for (int cy = 0; cy < ny; ++cy) {
      for (int cx = 0; cx < nx; ++cx) {
        const size_t c = static_cast<size_t>(cy) * nx + cx;
        const int32_t b0 = start[c], b1 = start[c + 1];
        for (int32_t a = b0; a < b1; ++a) {
          for (int32_t b = a + 1; b < b1; ++b) {
            const double d2 = SquaredDistance(sorted[a], sorted[b]);
            if (d2 <= reach2) f(order[a], order[b], d2);
          }
        }
        for (const auto& o : kOffsets) {
          int x = cx + o[0], y = cy + o[1];
          Vector2 shift{0, 0};
          if (x < 0 || x >= nx || y >= ny) {
            if (!periodic) continue;
            if (x < 0) x += nx, shift.x = -period;
            if (x >= nx) x -= nx, shift.x = period;
            if (y >= ny) y -= ny, shift.y = period;
          }
          const size_t e = static_cast<size_t>(y) * nx + x;
          const int32_t e0 = start[e], e1 = start[e + 1];
          for (int32_t a = b0; a < b1; ++a) {
            const Point2 pa = sorted[a] - shift;
            for (int32_t b = e0; b < e1; ++b) {
              const double d2 = SquaredDistance(pa, sorted[b]);
              if (d2 <= reach2) f(order[a], order[b], d2);
            }
          }
        }
      }
    }
  }

 private:
  const Packing& packing_;
  const double reach_;
};

void CheckConflicts(const Packing& packing, double r_max, PackingStats* stats) {
  double min_ratio2 = kInf;
  int64_t conflicts = 0;
  const bool uniform = packing.radii().empty();
  const double r_uniform = packing.empty() ? 0 : packing.radius(0);
  PairScan(packing, r_max).ForEachPair([&](int32_t i, int32_t j, double d2) {
    const double r = uniform ? r_uniform : std::min(packing.radius(i), packing.radius(j));
    min_ratio2 = std::min(min_ratio2, d2 / (r * r));
    const double limit = r * (1 - kEps);
    if (d2 < limit * limit) ++conflicts;
  });
  stats->min_distance_ratio = std::sqrt(min_ratio2);
  stats->conflict_count = conflicts;
  stats->conflict_free = conflicts == 0;
}

template <typename T>
absl::StatusOr<Gap> TorusOrPolygonCoverage(const Packing& packing, double r_max,
                                           const RunControl& control) {
  const Domain& domain = packing.domain();
  if (!domain.periodic()) return Coverage<T>(packing, Mode::kPolygon, r_max, 0, control);
  const double band = kBandWidthInRadii * r_max;
  if (band < domain.side()) {
    ASSIGN_OR_RETURN(Gap gap, Coverage<T>(packing, Mode::kTorusBand, r_max, band, control));
    // Every point of the square whose power is at most band^2 - r_max^2 has its power-nearest
    // disk within `band`, so the band copies hold it and the figures are exact. Otherwise (a huge
    // gap, or too few disks to triangulate) use the full 3x3 copy, which always suffices.
    const double limit = band * band - (std::is_same_v<T, Regular> ? r_max * r_max : 0);
    if (gap.ratio > -kInf && gap.band_power <= limit * (1 - 1e-6)) return gap;
  }
  return Coverage<T>(packing, Mode::kTorusFull, r_max, domain.side(), control);
}

absl::StatusOr<PackingStats> Verify(const Packing& packing, const RunControl& control) {
  PackingStats stats;
  const int64_t n = packing.size();
  stats.disk_count = n;
  stats.density = packing.density();
  double r_max = 0;
  for (int32_t i = 0; i < n; ++i) {
    const Point2 p = packing.center(i);
    const double r = packing.radius(i);
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(r) || r <= 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("disk ", i, " has a non-finite centre or a non-positive radius; ",
                       "every centre must be finite and every radius > 0"));
    }
    r_max = std::max(r_max, r);
  }
  control.Report({"verifying", n, 0});
  if (control.ShouldStop()) return control.StopStatus();
  CheckConflicts(packing, r_max, &stats);
  if (control.ShouldStop()) return control.StopStatus();
  control.Report({"verifying", n, 0.25});
  if (n == 0) {
    stats.maximal = false;
    stats.max_gap_ratio = kInf;
    return stats;
  }
  absl::StatusOr<Gap> gap = packing.sizing().uniform()
                                ? TorusOrPolygonCoverage<Delaunay>(packing, r_max, control)
                                : TorusOrPolygonCoverage<Regular>(packing, r_max, control);
  if (!gap.ok()) return gap.status();
  if (gap->ratio == -kInf) {
    return absl::InternalError("the verifier found no coverage candidates; this is a bug");
  }
  stats.max_gap_ratio = gap->ratio;
  stats.max_gap_point = gap->point;
  stats.maximal = gap->ratio <= 1 + kEps;
  control.Report({"verifying", n, 1});
  return stats;
}

}  // namespace

// Conflicts are searched among pairs closer than 2 r_max: min_distance_ratio is the minimum
// over those, which is the true minimum whenever the packing is maximal (every disk then has a
// neighbour within 2 r_max) and otherwise only misses ratios above 2 r_max / r_max' >= 2.
// For variable radii, max_gap_ratio is the maximum of min_i |x - p_i| / r_i over the power-diagram
// candidates, where the power function has its maximum; it exceeds 1 + eps iff D is not covered.
absl::StatusOr<PackingStats> VerifyPacking(const Packing& packing, const RunControl& control) {
  return StatusOfThrowing("verifying the packing", "verify a smaller packing",
                          [&] { return Verify(packing, control); });
}

}  // namespace disktune

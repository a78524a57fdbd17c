#include "client/fibre_rve.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace disktune {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Xy {
  double x = 0;
  double y = 0;
};

double WrapInto(double t, double side) {
  if (t < 0) t += side;
  if (t >= side) t -= side;
  return t;
}

// How close the fibres' circles come to being tangent to the border lines or to passing through
// the corner when the window is shifted by (sx, sy): the mesh needs this margin to stay clear of
// slivers.
double BorderMargin(const std::vector<Xy>& centres, double side, double r, double sx, double sy) {
  double margin = std::numeric_limits<double>::infinity();
  for (const Xy& c : centres) {
    const double u = WrapInto(c.x + sx, side), v = WrapInto(c.y + sy, side);
    const double dx = std::min(u, side - u), dy = std::min(v, side - v);
    margin =
        std::min({margin, std::abs(dx - r), std::abs(dy - r), std::abs(std::hypot(dx, dy) - r)});
  }
  return margin;
}

// A crossing of a fibre circle with the border lines x = 0 (mod L) or y = 0 (mod L), computed once
// a fibre so that both sides of the border use the same coordinate.
struct CrossingKey {
  int64_t fibre = 0;
  bool vertical = false;  // on x = 0 (mod L): the coordinate is y; else on y = 0: it is x
  int sign = 1;           // centre -/+ the half chord
  friend bool operator<(const CrossingKey& a, const CrossingKey& b) {
    return std::tie(a.fibre, a.vertical, a.sign) < std::tie(b.fibre, b.vertical, b.sign);
  }
};

class GeoBuilder {
 public:
  // `size`: the name of the mesh size variable at the point.
  int Point(Xy p, const char* size = "lf") {
    absl::StrAppendFormat(&text_, "Point(%d) = {%.17g, %.17g, 0, %s};\n", ++points_, p.x, p.y,
                          size);
    return points_;
  }
  int Line(int a, int b) {
    absl::StrAppendFormat(&text_, "Line(%d) = {%d, %d};\n", ++curves_, a, b);
    return curves_;
  }
  int Circle(int a, int centre, int b) {
    absl::StrAppendFormat(&text_, "Circle(%d) = {%d, %d, %d};\n", ++curves_, a, centre, b);
    return curves_;
  }
  int Loop(const std::vector<int>& curves) {
    absl::StrAppendFormat(&text_, "Curve Loop(%d) = {%s};\n", ++loops_, Join(curves));
    return loops_;
  }
  int Surface(const std::vector<int>& loops) {
    absl::StrAppendFormat(&text_, "Plane Surface(%d) = {%s};\n", ++surfaces_, Join(loops));
    return surfaces_;
  }
  void Append(const std::string& s) { text_ += s; }
  std::string& text() { return text_; }

  static std::string Join(const std::vector<int>& tags) {
    std::string out;
    for (size_t k = 0; k < tags.size(); ++k) {
      if (k > 0) out += k % 16 == 0 ? ",\n  " : ", ";
      absl::StrAppend(&out, tags[k]);
    }
    return out;
  }

 private:
  std::string text_;
  int points_ = 0;
  int curves_ = 0;
  int loops_ = 0;
  int surfaces_ = 0;
};

// Green's theorem: the contribution of the arc of the circle (centre c, radius r) from angle a
// sweeping `sweep` (signed) to the area a loop encloses.
double ArcArea(Xy c, double r, double a, double sweep) {
  const double b = a + sweep;
  return 0.5 * (r * r * sweep + c.x * r * (std::sin(b) - std::sin(a)) -
                c.y * r * (std::cos(b) - std::cos(a)));
}

double SegmentArea(Xy p, Xy q) { return 0.5 * (p.x * q.y - q.x * p.y); }

absl::Status CheckNoOverlap(const std::vector<Xy>& c, double side, double r) {
  const double min_d2 = 4 * r * r * (1 - 1e-9) * (1 - 1e-9);
  const auto image = [side](double t) {
    if (t > side / 2) return t - side;
    if (t < -side / 2) return t + side;
    return t;
  };
  const auto check = [&](size_t i, size_t j) -> absl::Status {
    const double dx = image(c[j].x - c[i].x), dy = image(c[j].y - c[i].y);
    if (dx * dx + dy * dy < min_d2) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "fibres %d and %d overlap: their centres (%.17g, %.17g) and (%.17g, %.17g) are %.17g "
          "apart, under 2 R = %.17g",
          i, j, c[i].x, c[i].y, c[j].x, c[j].y, std::hypot(dx, dy), 2 * r));
    }
    return absl::OkStatus();
  };
  const int n = static_cast<int>(std::floor(side / (2 * r)));
  if (n < 3) {
    for (size_t i = 0; i < c.size(); ++i) {
      for (size_t j = i + 1; j < c.size(); ++j) {
        if (absl::Status s = check(i, j); !s.ok()) return s;
      }
    }
    return absl::OkStatus();
  }
  std::vector<std::vector<size_t>> cells(static_cast<size_t>(n) * n);
  const auto cell = [&](double t) { return std::min(n - 1, static_cast<int>(t / side * n)); };
  for (size_t i = 0; i < c.size(); ++i) cells[cell(c[i].y) * n + cell(c[i].x)].push_back(i);
  for (size_t i = 0; i < c.size(); ++i) {
    const int cx = cell(c[i].x), cy = cell(c[i].y);
    for (int oy = -1; oy <= 1; ++oy) {
      for (int ox = -1; ox <= 1; ++ox) {
        for (const size_t j : cells[((cy + oy + n) % n) * n + (cx + ox + n) % n]) {
          if (j <= i) continue;
          if (absl::Status s = check(i, j); !s.ok()) return s;
        }
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<FibreRve> BuildFibreRve(const std::vector<double>& xy, double side,
                                       double fibre_radius, const FibreRveOptions& options) {
  const double r = fibre_radius;
  if (!(std::isfinite(side) && side > 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("the RVE side must be finite and > 0, got ", side));
  }
  if (!(std::isfinite(r) && r > 0 && 4 * r < side)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "the fibre radius must be finite, > 0 and under a quarter of the side %.17g, got %.17g",
        side, r));
  }
  if (options.elements_per_fibre < 8 || options.elements_per_fibre > 4096) {
    return absl::InvalidArgumentError(
        absl::StrCat("elements per fibre must be in [8, 4096], got ", options.elements_per_fibre));
  }
  std::vector<Xy> centres(xy.size() / 2);
  for (size_t i = 0; i < centres.size(); ++i) {
    centres[i] = {xy[2 * i], xy[2 * i + 1]};
    if (!(centres[i].x >= 0 && centres[i].x < side && centres[i].y >= 0 && centres[i].y < side)) {
      return absl::InvalidArgumentError(
          absl::StrFormat("fibre %d's centre (%.17g, %.17g) is outside the square [0, %.17g)^2", i,
                          centres[i].x, centres[i].y, side));
    }
  }
  if (absl::Status s = CheckNoOverlap(centres, side, r); !s.ok()) return s;

  FibreRve rve;
  rve.fibre_count = static_cast<int64_t>(centres.size());
  // The window shift: the first of a low-discrepancy sequence of shifts with a margin of a tenth
  // of R, else the best of them.
  {
    double best = -1;
    for (int k = 0; k < 512 && best < 0.1 * r; ++k) {
      const double sx = std::fmod(k * 0.7548776662466927, 1.0) * side;
      const double sy = std::fmod(k * 0.5698402909980532, 1.0) * side;
      const double margin = BorderMargin(centres, side, r, sx, sy);
      if (margin > best) {
        best = margin;
        rve.shift_x = sx;
        rve.shift_y = sy;
      }
    }
    rve.border_margin = best / r;
  }
  for (Xy& c : centres) {
    c.x = WrapInto(c.x + rve.shift_x, side);
    c.y = WrapInto(c.y + rve.shift_y, side);
  }

  // The crossings with the border lines, one coordinate each.
  std::vector<std::pair<double, CrossingKey>> on_vertical, on_horizontal;
  std::vector<double> dx_of(centres.size()), dy_of(centres.size()), hx(centres.size()),
      hy(centres.size());
  for (size_t i = 0; i < centres.size(); ++i) {
    const Xy c = centres[i];
    dx_of[i] = c.x < side / 2 ? c.x : c.x - side;  // the centre's x from the line x = 0 (mod L)
    dy_of[i] = c.y < side / 2 ? c.y : c.y - side;
    if (std::abs(dx_of[i]) < r) {
      hx[i] = std::sqrt(r * r - dx_of[i] * dx_of[i]);
      for (const int s : {-1, 1}) {
        on_vertical.push_back(
            {WrapInto(c.y + s * hx[i], side), {static_cast<int64_t>(i), true, s}});
      }
    }
    if (std::abs(dy_of[i]) < r) {
      hy[i] = std::sqrt(r * r - dy_of[i] * dy_of[i]);
      for (const int s : {-1, 1}) {
        on_horizontal.push_back(
            {WrapInto(c.x + s * hy[i], side), {static_cast<int64_t>(i), false, s}});
      }
    }
  }
  std::sort(on_vertical.begin(), on_vertical.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::sort(on_horizontal.begin(), on_horizontal.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::map<CrossingKey, int> index_of;  // position in on_vertical / on_horizontal
  for (const auto* list : {&on_vertical, &on_horizontal}) {
    for (size_t k = 0; k < list->size(); ++k) {
      if (k > 0 && !((*list)[k].first > (*list)[k - 1].first)) {
        return absl::InvalidArgumentError(
            "two fibres cross the RVE border at the same point; the packing is degenerate");
      }
      index_of[(*list)[k].second] = static_cast<int>(k);
    }
  }
  const int nx = static_cast<int>(on_horizontal.size());
  const int ny = static_cast<int>(on_vertical.size());

  GeoBuilder geo;
  geo.Append(absl::StrFormat(
      "// disktune fibre RVE: %d fibres of radius R in the periodic square [0, L]^2.\n"
      "// %s\n"
      "// The window is shifted by (%.17g, %.17g) from the packing's square (mod L).\n"
      "// Physical surfaces: MATRIX, FIBRES, and FIBRE_k for fibre k (1-based; a fibre cut by the\n"
      "// border is several surfaces). Opposite border curves are periodic.\n"
      "SetFactory(\"Built-in\");\nL = %.17g;\nR = %.17g;\n"
      "lf = 2 * Pi * R / %d;  // on the fibres' circles\nlc = R / 2;  // inside\n"
      "Mesh.MeshSizeExtendFromBoundary = 0;\nMesh.MeshSizeMax = lc;\nMesh.Algorithm = 6;\n",
      rve.fibre_count, options.title, rve.shift_x, rve.shift_y, side, r,
      options.elements_per_fibre));

  // The border: corners, crossing points, and the sub-segments between them. The cyclic vertex
  // order runs counter-clockwise: bottom (x up), right (y up), top (x down), left (y down).
  const int c00 = geo.Point({0, 0}, "lc"), c10 = geo.Point({side, 0}, "lc"),
            c11 = geo.Point({side, side}, "lc"), c01 = geo.Point({0, side}, "lc");
  std::vector<int> bottom(nx), top(nx), left(ny), right(ny);
  for (int k = 0; k < nx; ++k) {
    bottom[k] = geo.Point({on_horizontal[k].first, 0});
    top[k] = geo.Point({on_horizontal[k].first, side});
  }
  for (int j = 0; j < ny; ++j) {
    left[j] = geo.Point({0, on_vertical[j].first});
    right[j] = geo.Point({side, on_vertical[j].first});
  }
  const auto chain = [](int first, const std::vector<int>& middle, int last) {
    std::vector<int> out{first};
    out.insert(out.end(), middle.begin(), middle.end());
    out.push_back(last);
    return out;
  };
  const std::vector<int> bottom_points = chain(c00, bottom, c10), top_points = chain(c01, top, c11),
                         left_points = chain(c00, left, c01), right_points = chain(c10, right, c11);
  std::vector<int> bottom_lines, top_lines, left_lines, right_lines;
  for (int k = 0; k <= nx; ++k) {
    bottom_lines.push_back(geo.Line(bottom_points[k], bottom_points[k + 1]));
    top_lines.push_back(geo.Line(top_points[k], top_points[k + 1]));
  }
  for (int j = 0; j <= ny; ++j) {
    left_lines.push_back(geo.Line(left_points[j], left_points[j + 1]));
    right_lines.push_back(geo.Line(right_points[j], right_points[j + 1]));
  }
  // Cyclic vertices: their coordinates and points, and segment s (vertex s to s + 1) as a signed
  // curve.
  const int vertex_count = 2 * nx + 2 * ny + 4;
  std::vector<Xy> vertex_xy;
  std::vector<int> vertex_point, segment_curve;
  for (int k = 0; k <= nx; ++k) {
    vertex_xy.push_back({k == 0 ? 0 : on_horizontal[k - 1].first, 0});
    vertex_point.push_back(bottom_points[k]);
    segment_curve.push_back(bottom_lines[k]);
  }
  for (int j = 0; j <= ny; ++j) {
    vertex_xy.push_back({side, j == 0 ? 0 : on_vertical[j - 1].first});
    vertex_point.push_back(right_points[j]);
    segment_curve.push_back(right_lines[j]);
  }
  for (int k = nx; k >= 0; --k) {
    vertex_xy.push_back({k == nx ? side : on_horizontal[k].first, side});
    vertex_point.push_back(top_points[k + 1]);
    segment_curve.push_back(-top_lines[k]);
  }
  for (int j = ny; j >= 0; --j) {
    vertex_xy.push_back({0, j == ny ? side : on_vertical[j].first});
    vertex_point.push_back(left_points[j + 1]);
    segment_curve.push_back(-left_lines[j]);
  }
  const auto left_vertex = [&](int j) { return 2 * nx + 2 * ny + 3 - j; };
  const auto right_vertex = [&](int j) { return nx + 2 + j; };
  const auto bottom_vertex = [&](int k) { return 1 + k; };
  const auto top_vertex = [&](int k) { return 2 * nx + ny + 2 - k; };
  const auto next_vertex = [vertex_count](int s) { return (s + 1) % vertex_count; };

  // The matrix's boundary pieces, each from a border vertex: the border segments no fibre piece
  // owns, and the fibre pieces' arcs reversed.
  struct MatrixEdge {
    std::vector<int> curves;
    int to = 0;
    double area = 0;
    bool used = false;
  };
  std::vector<int> segment_owner(vertex_count, -1);
  std::vector<std::vector<MatrixEdge>> edges_from(vertex_count);
  std::vector<int> hole_loops;

  for (size_t i = 0; i < centres.size(); ++i) {
    for (int oy = -1; oy <= 1; ++oy) {
      for (int ox = -1; ox <= 1; ++ox) {
        const Xy c{centres[i].x + ox * side, centres[i].y + oy * side};
        // Skip images whose disk misses the square (a bounding box near a corner may not).
        const double gx = std::clamp(c.x, 0.0, side) - c.x, gy = std::clamp(c.y, 0.0, side) - c.y;
        if (gx * gx + gy * gy >= r * r) continue;
        const int centre_point = geo.Point(c);
        // The arc of this circle from `from_point` at angle a, sweeping `sweep` counter-clockwise
        // to `to_point`, in parts under a quarter turn (Gmsh's circle arcs must stay under pi).
        const auto arc = [&](int from_point, double a, double sweep, int to_point) {
          const int parts = std::max(1, static_cast<int>(std::ceil(sweep / (kPi / 2) - 1e-9)));
          std::vector<int> curves;
          int previous = from_point;
          for (int q = 1; q <= parts; ++q) {
            const double t = a + sweep * q / parts;
            const int next =
                q == parts ? to_point : geo.Point({c.x + r * std::cos(t), c.y + r * std::sin(t)});
            curves.push_back(geo.Circle(previous, centre_point, next));
            previous = next;
          }
          return curves;
        };
        if (c.x - r > 0 && c.x + r < side && c.y - r > 0 && c.y + r < side) {
          const int first = geo.Point({c.x + r, c.y});
          const int loop = geo.Loop(arc(first, 0, 2 * kPi, first));
          hole_loops.push_back(loop);
          rve.fibre_of_surface.resize(geo.Surface({loop}) + 1, -1);
          rve.fibre_of_surface.back() = static_cast<int64_t>(i);
          rve.fibre_area += kPi * r * r;
          continue;
        }
        // A piece cut by the border: its crossings with the sides, by angle.
        struct Crossing {
          double angle;
          int vertex;
        };
        std::vector<Crossing> crossings;
        // The crossings with the lines x = 0 (mod L) (vertical) or y = 0 (mod L), the same
        // code with the axes swapped (`across`: the centre's coordinate across the line).
        const auto add_crossings = [&](bool vertical) {
          const double across = vertical ? c.x : c.y, along = vertical ? c.y : c.x;
          const double offset = vertical ? dx_of[i] : dy_of[i], half = vertical ? hx[i] : hy[i];
          if (!(std::abs(offset) < r)) return;
          const double line = across - offset;
          const bool low = std::abs(line) < side / 2, high = std::abs(line - side) < side / 2;
          for (const int s : {-1, 1}) {
            const double t = along + s * half;
            if (!((low || high) && t > 0 && t < side)) continue;
            const int k = index_of[{static_cast<int64_t>(i), vertical, s}];
            const double to_line = (low ? 0 : side) - across;
            crossings.push_back(
                {vertical ? std::atan2(s * half, to_line) : std::atan2(to_line, s * half),
                 vertical ? (low ? left_vertex(k) : right_vertex(k))
                          : (low ? bottom_vertex(k) : top_vertex(k))});
          }
        };
        add_crossings(true);
        add_crossings(false);
        if (crossings.size() < 2) {
          return absl::InternalError(
              absl::StrFormat("fibre %d's piece at offset (%d, %d) crosses the border %d times", i,
                              ox, oy, crossings.size()));
        }
        std::sort(crossings.begin(), crossings.end(),
                  [](const Crossing& a, const Crossing& b) { return a.angle < b.angle; });
        std::vector<int> loop;
        double area = 0;
        const int count = static_cast<int>(crossings.size());
        for (int k = 0; k < count; ++k) {
          const Crossing& a = crossings[k];
          const Crossing& b = crossings[(k + 1) % count];
          double sweep = b.angle - a.angle;
          if (sweep <= 0) sweep += 2 * kPi;
          const double mid = a.angle + sweep / 2;
          const Xy m{c.x + r * std::cos(mid), c.y + r * std::sin(mid)};
          if (m.x > 0 && m.x < side && m.y > 0 && m.y < side) {
            const std::vector<int> curves =
                arc(vertex_point[a.vertex], a.angle, sweep, vertex_point[b.vertex]);
            loop.insert(loop.end(), curves.begin(), curves.end());
            const double arc_area = ArcArea(c, r, a.angle, sweep);
            area += arc_area;
            MatrixEdge edge;
            edge.curves.assign(curves.rbegin(), curves.rend());
            for (int& curve : edge.curves) curve = -curve;
            edge.to = a.vertex;
            edge.area = -arc_area;
            edges_from[b.vertex].push_back(std::move(edge));
          } else {
            // Along the border, counter-clockwise, inside the fibre.
            for (int s = a.vertex; s != b.vertex; s = next_vertex(s)) {
              if (segment_owner[s] >= 0) {
                return absl::InternalError(absl::StrFormat(
                    "border segment %d is inside fibres %d and %d", s, segment_owner[s], i));
              }
              segment_owner[s] = static_cast<int>(i);
              loop.push_back(segment_curve[s]);
              area += SegmentArea(vertex_xy[s], vertex_xy[next_vertex(s)]);
            }
          }
        }
        rve.fibre_of_surface.resize(geo.Surface({geo.Loop(loop)}) + 1, -1);
        rve.fibre_of_surface.back() = static_cast<int64_t>(i);
        rve.fibre_area += area;
      }
    }
  }
  for (int s = 0; s < vertex_count; ++s) {
    if (segment_owner[s] >= 0) continue;
    MatrixEdge edge;
    edge.curves = {segment_curve[s]};
    edge.to = next_vertex(s);
    edge.area = SegmentArea(vertex_xy[s], vertex_xy[next_vertex(s)]);
    edges_from[s].push_back(std::move(edge));
  }
  // Each border vertex of the matrix has one way on: trace the loops. The largest holds the whole
  // fibres as holes; the others are slivers at corners that a fibre crosses near.
  struct MatrixLoop {
    std::vector<int> curves;
    double area = 0;
  };
  std::vector<MatrixLoop> matrix_loops;
  for (int start = 0; start < vertex_count; ++start) {
    if (edges_from[start].size() > 1) {
      return absl::InternalError(absl::StrCat("border vertex ", start, " starts ",
                                              edges_from[start].size(), " matrix curves"));
    }
    if (edges_from[start].empty() || edges_from[start][0].used) continue;
    MatrixLoop loop;
    int v = start;
    do {
      if (edges_from[v].size() != 1 || edges_from[v][0].used) {
        return absl::InternalError(absl::StrCat("the matrix boundary breaks at border vertex ", v));
      }
      MatrixEdge& edge = edges_from[v][0];
      edge.used = true;
      loop.curves.insert(loop.curves.end(), edge.curves.begin(), edge.curves.end());
      loop.area += edge.area;
      v = edge.to;
    } while (v != start);
    matrix_loops.push_back(std::move(loop));
  }
  std::sort(matrix_loops.begin(), matrix_loops.end(),
            [](const MatrixLoop& a, const MatrixLoop& b) { return a.area > b.area; });
  std::vector<int> matrix_surfaces;
  for (size_t k = 0; k < matrix_loops.size(); ++k) {
    std::vector<int> loops{geo.Loop(matrix_loops[k].curves)};
    if (k == 0) loops.insert(loops.end(), hole_loops.begin(), hole_loops.end());
    matrix_surfaces.push_back(geo.Surface(loops));
    rve.fibre_of_surface.resize(matrix_surfaces.back() + 1, -1);
    rve.matrix_area += matrix_loops[k].area;
  }
  rve.matrix_area -= kPi * r * r * static_cast<double>(hole_loops.size());

  geo.Append(absl::StrFormat("Periodic Curve {%s} = {%s} Translate {0, L, 0};\n",
                             GeoBuilder::Join(top_lines), GeoBuilder::Join(bottom_lines)));
  geo.Append(absl::StrFormat("Periodic Curve {%s} = {%s} Translate {L, 0, 0};\n",
                             GeoBuilder::Join(right_lines), GeoBuilder::Join(left_lines)));
  std::vector<int> fibre_surfaces;
  std::vector<std::vector<int>> surfaces_of_fibre(centres.size());
  for (size_t s = 0; s < rve.fibre_of_surface.size(); ++s) {
    if (rve.fibre_of_surface[s] < 0) continue;
    fibre_surfaces.push_back(static_cast<int>(s));
    surfaces_of_fibre[rve.fibre_of_surface[s]].push_back(static_cast<int>(s));
  }
  geo.Append(absl::StrFormat("Physical Surface(\"MATRIX\", 1) = {%s};\n",
                             GeoBuilder::Join(matrix_surfaces)));
  geo.Append(absl::StrFormat("Physical Surface(\"FIBRES\", 2) = {%s};\n",
                             GeoBuilder::Join(fibre_surfaces)));
  for (size_t i = 0; i < centres.size(); ++i) {
    geo.Append(absl::StrFormat("Physical Surface(\"FIBRE_%d\", %d) = {%s};\n", i + 1, i + 3,
                               GeoBuilder::Join(surfaces_of_fibre[i])));
  }
  rve.geo = std::move(geo.text());
  return rve;
}

}  // namespace disktune

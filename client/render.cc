#include "client/render.h"

#include <cairo-svg.h>
#include <cairo.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <numeric>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "server/engine/domain/wkt_reader.h"
#include "server/engine/geometry/geometry.h"
#include "server/engine/geometry/geometry3.h"
#include "server/engine/geometry/obtuse.h"

namespace disktune {
namespace {

constexpr double kMargin = 12;  // px around a drawing
// Plot frame margins: room for tick labels and axis labels.
constexpr double kPlotLeft = 70, kPlotRight = 20, kPlotTop = 36, kPlotBottom = 52;

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* c) const { cairo_destroy(c); }
};

// A surface for the canvas and its context, white; Finish() writes the file.
class Drawing {
 public:
  explicit Drawing(const Canvas& canvas) : canvas_(canvas) {
    if (canvas.format == ImageFormat::kSvg) {
      surface_.reset(cairo_svg_surface_create(canvas.path.c_str(), canvas.width, canvas.height));
      if (cairo_surface_status(surface_.get()) == CAIRO_STATUS_SUCCESS) {
        cairo_svg_surface_set_document_unit(surface_.get(), CAIRO_SVG_UNIT_PX);
      }
    } else {
      surface_.reset(cairo_image_surface_create(CAIRO_FORMAT_RGB24, canvas.width, canvas.height));
    }
    cr_.reset(cairo_create(surface_.get()));
    cairo_set_source_rgb(cr_.get(), 1, 1, 1);
    cairo_paint(cr_.get());
    cairo_select_font_face(cr_.get(), "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                           CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr_.get(), 13);
  }
  cairo_t* cr() const { return cr_.get(); }

  bool Finish(std::string* error) {
    cairo_status_t status = cairo_status(cr_.get());
    if (status == CAIRO_STATUS_SUCCESS && canvas_.format == ImageFormat::kPng) {
      cairo_surface_flush(surface_.get());
      status = cairo_surface_write_to_png(surface_.get(), canvas_.path.c_str());
    }
    cr_.reset();
    if (status == CAIRO_STATUS_SUCCESS && canvas_.format == ImageFormat::kSvg) {
      cairo_surface_finish(surface_.get());
      status = cairo_surface_status(surface_.get());
    }
    surface_.reset();
    if (status != CAIRO_STATUS_SUCCESS) {
      *error = "cannot write \"" + canvas_.path + "\": " + cairo_status_to_string(status);
      return false;
    }
    return true;
  }

 private:
  Canvas canvas_;
  std::unique_ptr<cairo_surface_t, SurfaceDeleter> surface_;
  std::unique_ptr<cairo_t, ContextDeleter> cr_;
};

bool CheckCanvas(const Canvas& canvas, std::string* error) {
  if (canvas.width < 16 || canvas.height < 16 || canvas.width > 8192 || canvas.height > 8192) {
    *error = "the picture's width and height must be 16 to 8192 pixels";
    return false;
  }
  return true;
}

// World coordinates (y up) to pixels, the box fitted into the canvas with its aspect kept.
struct WorldView {
  double x0 = 0, y0 = 0, scale = 1, px0 = 0, py0 = 0;

  WorldView(double lo_x, double lo_y, double hi_x, double hi_y, const Canvas& canvas) {
    const double w = std::max(hi_x - lo_x, 1e-300), h = std::max(hi_y - lo_y, 1e-300);
    scale = std::min((canvas.width - 2 * kMargin) / w, (canvas.height - 2 * kMargin) / h);
    x0 = lo_x;
    y0 = lo_y;
    px0 = (canvas.width - w * scale) / 2;
    py0 = (canvas.height + h * scale) / 2;
  }
  double X(double x) const { return px0 + (x - x0) * scale; }
  double Y(double y) const { return py0 - (y - y0) * scale; }
};

// The view that fits the outline (or, without one, the points) on the canvas.
WorldView FitView(const Outline& outline, const std::vector<double>& xy, const Canvas& canvas) {
  if (outline.torus_side > 0) {
    return WorldView(0, 0, outline.torus_side, outline.torus_side, canvas);
  }
  double lo_x = std::numeric_limits<double>::infinity(), lo_y = lo_x;
  double hi_x = -lo_x, hi_y = -lo_x;
  const auto extend = [&](const std::vector<double>& v) {
    for (size_t i = 0; i + 1 < v.size(); i += 2) {
      lo_x = std::min(lo_x, v[i]);
      hi_x = std::max(hi_x, v[i]);
      lo_y = std::min(lo_y, v[i + 1]);
      hi_y = std::max(hi_y, v[i + 1]);
    }
  };
  for (const auto& ring : outline.rings) extend(ring);
  if (!(lo_x <= hi_x)) extend(xy);
  if (!(lo_x <= hi_x)) lo_x = lo_y = 0, hi_x = hi_y = 1;
  return WorldView(lo_x, lo_y, hi_x, hi_y, canvas);
}

void DrawOutline(cairo_t* cr, const Outline& outline, const WorldView& view) {
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.5);
  if (outline.torus_side > 0) {
    cairo_rectangle(cr, view.X(0), view.Y(outline.torus_side), outline.torus_side * view.scale,
                    outline.torus_side * view.scale);
  } else {
    for (const auto& ring : outline.rings) {
      for (size_t i = 0; i + 1 < ring.size(); i += 2) {
        if (i == 0) {
          cairo_move_to(cr, view.X(ring[i]), view.Y(ring[i + 1]));
        } else {
          cairo_line_to(cr, view.X(ring[i]), view.Y(ring[i + 1]));
        }
      }
      cairo_close_path(cr);
    }
  }
  cairo_stroke(cr);
}

void ClipToTorus(cairo_t* cr, const Outline& outline, const WorldView& view) {
  if (outline.torus_side <= 0) return;
  cairo_rectangle(cr, view.X(0), view.Y(outline.torus_side), outline.torus_side * view.scale,
                  outline.torus_side * view.scale);
  cairo_clip(cr);
}

void DrawTitle(cairo_t* cr, const std::string& title, double width) {
  if (title.empty()) return;
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_font_size(cr, 15);
  cairo_text_extents_t e;
  cairo_text_extents(cr, title.c_str(), &e);
  cairo_move_to(cr, (width - e.width) / 2 - e.x_bearing, 22);
  cairo_show_text(cr, title.c_str());
  cairo_set_font_size(cr, 13);
}

// A "nice" tick step (1, 2 or 5 times a power of ten) giving about `target` ticks over span.
double TickStep(double span, int target) {
  const double raw = span / std::max(target, 1);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double m : {1.0, 2.0, 5.0}) {
    if (m * p >= raw) return m * p;
  }
  return 10 * p;
}

std::string TickLabel(double v, double step) {
  char buf[32];
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  std::snprintf(buf, sizeof buf, "%.*f", std::min(decimals, 6), std::abs(v) < step * 1e-9 ? 0 : v);
  return buf;
}

// Axes over [x_lo, x_hi] x [y_lo, y_hi] in the plot frame, with ticks and labels.
struct PlotFrame {
  double left, right, top, bottom;  // pixels
  double x_lo, x_hi, y_lo, y_hi;

  PlotFrame(const Canvas& canvas, double x_lo_, double x_hi_, double y_lo_, double y_hi_)
      : left(kPlotLeft),
        right(canvas.width - kPlotRight),
        top(kPlotTop),
        bottom(canvas.height - kPlotBottom),
        x_lo(x_lo_),
        x_hi(x_hi_ > x_lo_ ? x_hi_ : x_lo_ + 1),
        y_lo(y_lo_),
        y_hi(y_hi_ > y_lo_ ? y_hi_ : y_lo_ + 1) {}
  double X(double x) const { return left + (x - x_lo) / (x_hi - x_lo) * (right - left); }
  double Y(double y) const { return bottom - (y - y_lo) / (y_hi - y_lo) * (bottom - top); }

  void Draw(cairo_t* cr, const PlotText& text, double width) const {
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1);
    cairo_rectangle(cr, left, top, right - left, bottom - top);
    cairo_stroke(cr);
    cairo_text_extents_t e;
    const double xs = TickStep(x_hi - x_lo, std::max(2, static_cast<int>((right - left) / 90)));
    for (double t = std::ceil(x_lo / xs) * xs; t <= x_hi + xs * 1e-9; t += xs) {
      cairo_move_to(cr, X(t), bottom);
      cairo_line_to(cr, X(t), bottom + 5);
      cairo_stroke(cr);
      const std::string label = TickLabel(t, xs);
      cairo_text_extents(cr, label.c_str(), &e);
      cairo_move_to(cr, X(t) - e.width / 2 - e.x_bearing, bottom + 19);
      cairo_show_text(cr, label.c_str());
    }
    const double ys = TickStep(y_hi - y_lo, std::max(2, static_cast<int>((bottom - top) / 60)));
    for (double t = std::ceil(y_lo / ys) * ys; t <= y_hi + ys * 1e-9; t += ys) {
      cairo_move_to(cr, left - 5, Y(t));
      cairo_line_to(cr, left, Y(t));
      cairo_stroke(cr);
      const std::string label = TickLabel(t, ys);
      cairo_text_extents(cr, label.c_str(), &e);
      cairo_move_to(cr, left - 8 - e.width - e.x_bearing, Y(t) + e.height / 2);
      cairo_show_text(cr, label.c_str());
    }
    cairo_text_extents(cr, text.x_label.c_str(), &e);
    cairo_move_to(cr, (left + right) / 2 - e.width / 2 - e.x_bearing, bottom + 40);
    cairo_show_text(cr, text.x_label.c_str());
    cairo_save(cr);
    cairo_text_extents(cr, text.y_label.c_str(), &e);
    cairo_move_to(cr, 18, (top + bottom) / 2 + e.width / 2);
    cairo_rotate(cr, -M_PI / 2);
    cairo_show_text(cr, text.y_label.c_str());
    cairo_restore(cr);
    DrawTitle(cr, text.title, width);
  }
};

}  // namespace

bool ImageFormatForPath(const std::string& path, ImageFormat* format) {
  const size_t dot = path.rfind('.');
  if (dot == std::string::npos || path.find('/', dot) != std::string::npos) return false;
  std::string ext = path.substr(dot + 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == "svg") {
    *format = ImageFormat::kSvg;
  } else if (ext == "png") {
    *format = ImageFormat::kPng;
  } else {
    return false;
  }
  return true;
}

absl::Status ReadOutlineWkt(std::string_view wkt, Outline* outline) {
  absl::StatusOr<MultiPolygon> polygons = ReadWkt(wkt);
  if (!polygons.ok()) return polygons.status();
  *outline = Outline();
  for (const Polygon& polygon : *polygons) {
    for (const Ring& ring : polygon.rings) {
      std::vector<double> xy;
      xy.reserve(2 * ring.size());
      // The closing edge is implied (cairo_close_path); a repeated first vertex would add a
      // zero-length one.
      const size_t n =
          ring.size() > 1 && ring.front() == ring.back() ? ring.size() - 1 : ring.size();
      for (size_t i = 0; i < n; ++i) {
        xy.push_back(ring[i].x);
        xy.push_back(ring[i].y);
      }
      outline->rings.push_back(std::move(xy));
    }
  }
  return absl::OkStatus();
}

bool RenderPacking(const Outline& outline, const std::vector<double>& xy,
                   const std::vector<double>& radius, const Canvas& canvas, std::string* error) {
  if (!CheckCanvas(canvas, error)) return false;
  if (xy.size() != 2 * radius.size()) {
    *error = "the packing has " + std::to_string(xy.size() / 2) + " centres but " +
             std::to_string(radius.size()) + " radii";
    return false;
  }
  const WorldView view = FitView(outline, xy, canvas);
  Drawing drawing(canvas);
  cairo_t* cr = drawing.cr();
  cairo_save(cr);
  ClipToTorus(cr, outline, view);
  const double side = outline.torus_side;
  const int copies = side > 0 ? 1 : 0;
  for (size_t i = 0; i < radius.size(); ++i) {
    const double r = radius[i] / 2;  // half-radius: the non-overlapping disks
    for (int sx = -copies; sx <= copies; ++sx) {
      for (int sy = -copies; sy <= copies; ++sy) {
        const double x = xy[2 * i] + sx * side, y = xy[2 * i + 1] + sy * side;
        if (side > 0 && (x + r < 0 || x - r > side || y + r < 0 || y - r > side)) continue;
        cairo_new_sub_path(cr);
        cairo_arc(cr, view.X(x), view.Y(y), r * view.scale, 0, 2 * M_PI);
      }
    }
  }
  cairo_set_source_rgb(cr, 0.55, 0.70, 0.90);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0.10, 0.20, 0.45);
  cairo_set_line_width(cr, 0.5);
  cairo_stroke(cr);
  cairo_restore(cr);
  DrawOutline(cr, outline, view);
  return drawing.Finish(error);
}

bool RenderMesh(const Outline& outline, const std::vector<double>& xy,
                const std::vector<int32_t>& triangles, const std::vector<int32_t>& offsets,
                double period, const Canvas& canvas, std::string* error) {
  if (!CheckCanvas(canvas, error)) return false;
  const int64_t vertices = static_cast<int64_t>(xy.size() / 2);
  const bool periodic = period > 0;
  if (triangles.size() % 3 != 0 || (periodic && offsets.size() != 2 * triangles.size())) {
    *error = "the mesh's triangles and offsets do not match";
    return false;
  }
  for (const int32_t v : triangles) {
    if (v < 0 || v >= vertices) {
      *error = "the mesh refers to vertex " + std::to_string(v) + " of " + std::to_string(vertices);
      return false;
    }
  }
  const WorldView view = FitView(outline, xy, canvas);
  Drawing drawing(canvas);
  cairo_t* cr = drawing.cr();
  cairo_save(cr);
  ClipToTorus(cr, outline, view);
  // Two passes (fill, then all edges), obtuse and acute triangles each as one path.
  const auto trace = [&](bool obtuse_pass, bool* any) {
    for (size_t t = 0; t < triangles.size() / 3; ++t) {
      double px[3], py[3];
      for (int k = 0; k < 3; ++k) {
        const int32_t v = triangles[3 * t + k];
        px[k] = xy[2 * v];
        py[k] = xy[2 * v + 1];
        if (periodic) {
          px[k] += period * offsets[6 * t + 2 * k];
          py[k] += period * offsets[6 * t + 2 * k + 1];
        }
      }
      const bool obtuse = IsObtuseTriangle({px[0], py[0]}, {px[1], py[1]}, {px[2], py[2]});
      if (obtuse != obtuse_pass) continue;
      const double min_x = std::min({px[0], px[1], px[2]}), max_x = std::max({px[0], px[1], px[2]});
      const double min_y = std::min({py[0], py[1], py[2]}), max_y = std::max({py[0], py[1], py[2]});
      const int copies = periodic ? 1 : 0;
      for (int sx = -copies; sx <= copies; ++sx) {
        for (int sy = -copies; sy <= copies; ++sy) {
          const double dx = sx * period, dy = sy * period;
          if (periodic &&
              (max_x + dx < 0 || min_x + dx > period || max_y + dy < 0 || min_y + dy > period)) {
            continue;
          }
          cairo_move_to(cr, view.X(px[0] + dx), view.Y(py[0] + dy));
          cairo_line_to(cr, view.X(px[1] + dx), view.Y(py[1] + dy));
          cairo_line_to(cr, view.X(px[2] + dx), view.Y(py[2] + dy));
          cairo_close_path(cr);
          *any = true;
        }
      }
    }
  };
  bool any = false;
  trace(false, &any);
  cairo_set_source_rgb(cr, 0.93, 0.93, 0.93);
  cairo_set_line_width(cr, 0.6);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0.25, 0.25, 0.25);
  cairo_stroke(cr);
  trace(true, &any);
  cairo_set_source_rgb(cr, 1, 0, 0);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0.25, 0.25, 0.25);
  cairo_stroke(cr);
  cairo_restore(cr);
  DrawOutline(cr, outline, view);
  return drawing.Finish(error);
}

bool RenderHistogram(const PlotText& text, double lo, double hi, const std::vector<int64_t>& counts,
                     const Canvas& canvas, std::string* error) {
  if (!CheckCanvas(canvas, error)) return false;
  if (counts.empty() || !(hi > lo)) {
    *error = "the histogram is empty";
    return false;
  }
  int64_t top = 0;
  for (const int64_t c : counts) top = std::max(top, c);
  Drawing drawing(canvas);
  cairo_t* cr = drawing.cr();
  const PlotFrame frame(canvas, lo, hi, 0, top > 0 ? 1.05 * static_cast<double>(top) : 1);
  const double width = (hi - lo) / static_cast<double>(counts.size());
  for (size_t i = 0; i < counts.size(); ++i) {
    if (counts[i] == 0) continue;
    const double x0 = frame.X(lo + i * width), x1 = frame.X(lo + (i + 1) * width);
    const double y = frame.Y(static_cast<double>(counts[i]));
    cairo_rectangle(cr, x0, y, std::max(x1 - x0, 0.5), frame.bottom - y);
  }
  cairo_set_source_rgb(cr, 0.25, 0.45, 0.75);
  cairo_fill(cr);
  frame.Draw(cr, text, canvas.width);
  return drawing.Finish(error);
}

bool RenderHistogramComparison(const PlotText& text, double lo, double hi,
                               const std::vector<int64_t>& before, const std::string& before_label,
                               const std::vector<int64_t>& after, const std::string& after_label,
                               double mark, const Canvas& canvas, std::string* error) {
  if (!CheckCanvas(canvas, error)) return false;
  if (before.empty() || before.size() != after.size() || !(hi > lo)) {
    *error = "the two histograms are empty or have different bins";
    return false;
  }
  int64_t top = 0;
  for (size_t i = 0; i < before.size(); ++i) top = std::max({top, before[i], after[i]});
  Drawing drawing(canvas);
  cairo_t* cr = drawing.cr();
  const PlotFrame frame(canvas, lo, hi, 0, top > 0 ? 1.05 * static_cast<double>(top) : 1);
  const double width = (hi - lo) / static_cast<double>(before.size());
  const auto bars = [&](const std::vector<int64_t>& counts) {
    for (size_t i = 0; i < counts.size(); ++i) {
      if (counts[i] == 0) continue;
      const double x0 = frame.X(lo + i * width), x1 = frame.X(lo + (i + 1) * width);
      const double y = frame.Y(static_cast<double>(counts[i]));
      cairo_rectangle(cr, x0, y, std::max(x1 - x0, 0.5), frame.bottom - y);
    }
    cairo_fill(cr);
  };
  cairo_set_source_rgb(cr, 0.72, 0.72, 0.72);
  bars(before);
  cairo_set_source_rgba(cr, 0.2, 0.4, 0.8, 0.75);
  bars(after);
  if (mark > lo && mark < hi) {
    cairo_set_source_rgb(cr, 0.85, 0.1, 0.1);
    cairo_set_line_width(cr, 1.5);
    cairo_move_to(cr, frame.X(mark), frame.top);
    cairo_line_to(cr, frame.X(mark), frame.bottom);
    cairo_stroke(cr);
  }
  // The legend, top right.
  const double lx = frame.right - 230, ly = frame.top + 10;
  const std::pair<const std::string*, std::array<double, 3>> entries[] = {
      {&before_label, {0.72, 0.72, 0.72}}, {&after_label, {0.2, 0.4, 0.8}}};
  for (int k = 0; k < 2; ++k) {
    const auto& [label, rgb] = entries[k];
    cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
    cairo_rectangle(cr, lx, ly + 18 * k, 12, 12);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_move_to(cr, lx + 18, ly + 18 * k + 11);
    cairo_show_text(cr, label->c_str());
  }
  frame.Draw(cr, text, canvas.width);
  return drawing.Finish(error);
}

bool RenderLinePlot(const PlotText& text, const std::vector<double>& x,
                    const std::vector<double>& y, double reference_y, const Canvas& canvas,
                    std::string* error) {
  return RenderLinePlots(text, {PlotSeries{"", x, y}}, reference_y, canvas, error);
}

bool RenderLinePlots(const PlotText& text, const std::vector<PlotSeries>& series,
                     double reference_y, const Canvas& canvas, std::string* error) {
  if (!CheckCanvas(canvas, error)) return false;
  double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo, y_lo = x_lo, y_hi = -x_lo;
  for (const PlotSeries& s : series) {
    if (s.x.size() != s.y.size()) {
      *error = "the plot has " + std::to_string(s.x.size()) + " x values but " +
               std::to_string(s.y.size()) + " y values";
      return false;
    }
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      x_lo = std::min(x_lo, s.x[i]);
      x_hi = std::max(x_hi, s.x[i]);
      y_lo = std::min(y_lo, s.y[i]);
      y_hi = std::max(y_hi, s.y[i]);
    }
  }
  if (!(x_lo <= x_hi)) {
    *error = "the plot has no finite point";
    return false;
  }
  if (std::isfinite(reference_y)) {
    y_lo = std::min(y_lo, reference_y);
    y_hi = std::max(y_hi, reference_y);
  }
  // Start at 0 when all values are non-negative (power, g), with headroom above.
  if (y_lo >= 0) y_lo = 0;
  const double pad = 0.05 * (y_hi - y_lo > 0 ? y_hi - y_lo : 1);
  const PlotFrame frame(canvas, x_lo >= 0 ? 0 : x_lo, x_hi, y_lo < 0 ? y_lo - pad : y_lo,
                        y_hi + pad);
  Drawing drawing(canvas);
  cairo_t* cr = drawing.cr();
  if (std::isfinite(reference_y)) {
    const double dash[] = {6, 4};
    cairo_set_dash(cr, dash, 2, 0);
    cairo_set_source_rgb(cr, 0.5, 0.5, 0.5);
    cairo_set_line_width(cr, 1);
    cairo_move_to(cr, frame.left, frame.Y(reference_y));
    cairo_line_to(cr, frame.right, frame.Y(reference_y));
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
  }
  // The first series in the single plot's blue, then distinct hues.
  static constexpr double kColours[][3] = {{0.1, 0.3, 0.7}, {0.85, 0.35, 0.1}, {0.1, 0.6, 0.25},
                                           {0.6, 0.2, 0.6}, {0.4, 0.4, 0.4},   {0.8, 0.7, 0.1}};
  for (size_t k = 0; k < series.size(); ++k) {
    const PlotSeries& s = series[k];
    bool pen_down = false;
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        pen_down = false;
        continue;
      }
      if (pen_down) {
        cairo_line_to(cr, frame.X(s.x[i]), frame.Y(s.y[i]));
      } else {
        cairo_move_to(cr, frame.X(s.x[i]), frame.Y(s.y[i]));
        pen_down = true;
      }
    }
    const double* c = kColours[k % 6];
    cairo_set_source_rgb(cr, c[0], c[1], c[2]);
    cairo_set_line_width(cr, 1.6);
    cairo_stroke(cr);
    if (!s.label.empty()) {
      const double y = frame.top + 16 + 16 * static_cast<double>(k);
      cairo_move_to(cr, frame.right - 150, y - 4);
      cairo_line_to(cr, frame.right - 125, y - 4);
      cairo_stroke(cr);
      cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
      cairo_set_font_size(cr, 12);
      cairo_move_to(cr, frame.right - 118, y);
      cairo_show_text(cr, s.label.c_str());
    }
  }
  frame.Draw(cr, text, canvas.width);
  return drawing.Finish(error);
}

bool RenderSpectrumImage(const PlotText& text, int side, const std::vector<float>& image,
                         const Canvas& canvas, std::string* error) {
  if (!CheckCanvas(canvas, error)) return false;
  if (side < 1 || side % 2 != 1 ||
      image.size() != static_cast<size_t>(side) * static_cast<size_t>(side)) {
    *error = "the spectrum image is not an odd side x side square (side " + std::to_string(side) +
             ", " + std::to_string(image.size()) + " values)";
    return false;
  }
  const int m = side / 2;
  const size_t centre = static_cast<size_t>(m) * side + m;
  float top = 0, low = std::numeric_limits<float>::infinity();
  for (size_t i = 0; i < image.size(); ++i) {
    if (i == centre || !std::isfinite(image[i])) continue;
    top = std::max(top, image[i]);
    if (image[i] > 0) low = std::min(low, image[i]);
  }
  const double log_top = top > 0 ? std::log10(top) : 0;
  const double log_low =
      std::isfinite(low) ? std::max<double>(std::log10(low), log_top - 6) : log_top - 6;
  const double span = log_top > log_low ? log_top - log_low : 1;
  std::unique_ptr<cairo_surface_t, SurfaceDeleter> pixels(
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, side, side));
  cairo_surface_flush(pixels.get());
  unsigned char* data = cairo_image_surface_get_data(pixels.get());
  const int stride = cairo_image_surface_get_stride(pixels.get());
  if (data == nullptr) {
    *error = "out of memory for a spectrum image of side " + std::to_string(side);
    return false;
  }
  for (int row = 0; row < side; ++row) {
    // Image row `row` holds b = row - m; pixel rows run downwards, so b = m is at the top.
    uint32_t* out =
        reinterpret_cast<uint32_t*>(data + static_cast<size_t>(side - 1 - row) * stride);
    for (int col = 0; col < side; ++col) {
      const size_t i = static_cast<size_t>(row) * side + col;
      double t = 1;
      if (i != centre) {
        const double v = image[i];
        t = v > 0 && std::isfinite(v) ? std::clamp((std::log10(v) - log_low) / span, 0.0, 1.0) : 0;
      }
      const uint32_t g = static_cast<uint32_t>(std::lround(255 * t));
      out[col] = (g << 16) | (g << 8) | g;
    }
  }
  cairo_surface_mark_dirty(pixels.get());

  Drawing drawing(canvas);
  cairo_t* cr = drawing.cr();
  // A square frame as large as fits under the title, axes in integer frequencies.
  const double room_w = canvas.width - kPlotLeft - kPlotRight;
  const double room_h = canvas.height - kPlotTop - kPlotBottom;
  const double extent = std::max(1.0, std::min(room_w, room_h));
  Canvas square = canvas;
  square.width = static_cast<int>(std::lround(kPlotLeft + kPlotRight + extent));
  square.height = static_cast<int>(std::lround(kPlotTop + kPlotBottom + extent));
  PlotFrame frame(square, -m - 0.5, m + 0.5, -m - 0.5, m + 0.5);
  const double shift = (canvas.width - square.width) / 2.0;
  frame.left += shift;
  frame.right += shift;
  cairo_save(cr);
  cairo_rectangle(cr, frame.left, frame.top, extent, extent);
  cairo_clip(cr);
  cairo_translate(cr, frame.left, frame.top);
  cairo_scale(cr, extent / side, extent / side);
  cairo_set_source_surface(cr, pixels.get(), 0, 0);
  cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
  cairo_paint(cr);
  cairo_restore(cr);
  frame.Draw(cr, text, canvas.width);
  return drawing.Finish(error);
}

bool RenderSurfaceMesh(const std::vector<double>& xyz, const std::vector<int32_t>& triangles,
                       const std::array<double, 3>& view, const Canvas& canvas,
                       std::string* error) {
  if (!CheckCanvas(canvas, error)) return false;
  const auto vertices = static_cast<int64_t>(xyz.size() / 3);
  if (xyz.size() % 3 != 0 || triangles.size() % 3 != 0) {
    *error = "the surface mesh's vertices or triangles are not in threes";
    return false;
  }
  for (const int32_t v : triangles) {
    if (v < 0 || v >= vertices) {
      *error = "the mesh refers to vertex " + std::to_string(v) + " of " + std::to_string(vertices);
      return false;
    }
  }
  const Vector3 look{view[0], view[1], view[2]};
  const double look_length = Length(look);
  if (!std::isfinite(look_length) || !(look_length > 0)) {
    *error = "the view direction must be finite and not 0";
    return false;
  }
  // The eye's frame: w towards the eye, u to the right, v up (y up unless looking along y).
  const Vector3 w = (-1.0 / look_length) * look;
  const Vector3 up = std::abs(w.y) > 0.99 ? Vector3{0, 0, 1} : Vector3{0, 1, 0};
  Vector3 u = Cross(up, w);
  u = (1.0 / Length(u)) * u;
  const Vector3 v = Cross(w, u);
  const auto point = [&](int32_t k) {
    const size_t i = 3 * static_cast<size_t>(k);
    return Point3{xyz[i], xyz[i + 1], xyz[i + 2]};
  };
  const auto along = [](Point3 p, Vector3 axis) { return Dot(p - Point3{}, axis); };
  double lo_u = std::numeric_limits<double>::infinity(), hi_u = -lo_u, lo_v = lo_u, hi_v = -lo_u;
  for (const int32_t k : triangles) {
    const Point3 p = point(k);
    lo_u = std::min(lo_u, along(p, u)), hi_u = std::max(hi_u, along(p, u));
    lo_v = std::min(lo_v, along(p, v)), hi_v = std::max(hi_v, along(p, v));
  }
  const size_t count = triangles.size() / 3;
  Drawing drawing(canvas);
  cairo_t* cr = drawing.cr();
  if (count == 0) return drawing.Finish(error);
  const double margin = 0.04 * std::min(canvas.width, canvas.height);
  const double span = std::max({hi_u - lo_u, hi_v - lo_v, 1e-300});
  const double scale =
      std::min(canvas.width - 2 * margin, canvas.height - 2 * margin) / std::max(span, 1e-300);
  const double cx = 0.5 * (lo_u + hi_u), cy = 0.5 * (lo_v + hi_v);
  const auto screen_x = [&](Point3 p) { return 0.5 * canvas.width + scale * (along(p, u) - cx); };
  const auto screen_y = [&](Point3 p) { return 0.5 * canvas.height - scale * (along(p, v) - cy); };
  // Painter's order: the farthest triangles (least mean depth towards the eye) first.
  std::vector<double> depth(count);
  for (size_t t = 0; t < count; ++t) {
    depth[t] = along(point(triangles[3 * t]), w) + along(point(triangles[3 * t + 1]), w) +
               along(point(triangles[3 * t + 2]), w);
  }
  std::vector<size_t> order(count);
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return depth[a] < depth[b]; });
  const double edge_width = count > 20000 ? 0.15 : count > 2000 ? 0.3 : 0.6;
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  for (const size_t t : order) {
    const Point3 a = point(triangles[3 * t]), b = point(triangles[3 * t + 1]),
                 c = point(triangles[3 * t + 2]);
    const Vector3 n = Cross(b - a, c - a);
    const double n_length = Length(n);
    const double facing = n_length > 0 ? std::abs(Dot(n, w)) / n_length : 0;
    const double light = 0.25 + 0.75 * facing;
    const double largest =
        std::max({CornerAngleDeg3D(a, b, c), CornerAngleDeg3D(b, c, a), CornerAngleDeg3D(c, a, b)});
    cairo_move_to(cr, screen_x(a), screen_y(a));
    cairo_line_to(cr, screen_x(b), screen_y(b));
    cairo_line_to(cr, screen_x(c), screen_y(c));
    cairo_close_path(cr);
    if (IsObtuseLargestAngle(largest)) {
      cairo_set_source_rgb(cr, 0.8 + 0.2 * light, 0.05 * light, 0.05 * light);
    } else {
      const double grey = 0.2 + 0.7 * light;
      cairo_set_source_rgb(cr, grey, grey, grey);
    }
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.12, 0.12, 0.12);
    cairo_set_line_width(cr, edge_width);
    cairo_stroke(cr);
  }
  return drawing.Finish(error);
}

}  // namespace disktune

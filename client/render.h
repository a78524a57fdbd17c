// Pictures of a session for people (SVG or PNG through cairo): the packing, its mesh with the
// obtuse triangles in red (the paper's Figures 8 and 9), the angle histogram, line plots of the
// radial power, anisotropy and g(r), and the log-scaled spectrum image. No gRPC here: plain
// arrays in, a file out, so the pictures are testable alone. The WKT reading and the obtuse rule
// are the server's own (disktune_engine_shared).
#ifndef DISKTUNE_CLIENT_RENDER_H_
#define DISKTUNE_CLIENT_RENDER_H_

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"

namespace disktune {

enum class ImageFormat { kSvg, kPng };

// By the file name's extension (.svg, .png, any case); false for others.
bool ImageFormatForPath(const std::string& path, ImageFormat* format);

// Where a picture goes: the file, its format and its size in pixels (SVG: px units).
struct Canvas {
  std::string path;
  ImageFormat format = ImageFormat::kPng;
  int width = 800;
  int height = 800;
};

// The domain outline: the torus square [0, side]^2 when side > 0, else polygon rings
// (2 values a vertex, the closing edge implied).
struct Outline {
  double torus_side = 0;
  std::vector<std::vector<double>> rings;
};

// The rings of a polygon domain's WKT POLYGON or MULTIPOLYGON into `outline` (torus_side 0),
// read by the server's own reader (server/engine/wkt_reader.h) so that the outline drawn is the
// domain sampled; each ring's repeated closing vertex is left out. The reader's INVALID_ARGUMENT
// when the text is not such WKT.
absl::Status ReadOutlineWkt(std::string_view wkt, Outline* outline);

// Each Render* writes one picture to canvas.path and returns true, or false with *error set
// (a cairo failure, an unwritable file, inconsistent input).

// Disks drawn at half their radius (the non-overlapping disks of the density, as the paper's
// figures show them), with the domain outline; on the torus copies across the edges, clipped.
// `xy`: 2 a disk; `radius`: 1 a disk.
bool RenderPacking(const Outline& outline, const std::vector<double>& xy,
                   const std::vector<double>& radius, const Canvas& canvas, std::string* error);

// The triangles of a mesh (3 vertex indices each into `xy`), obtuse ones filled red (by the
// server's rule, server/engine/obtuse.h, so they are the triangles obtuse_count counts), others
// light grey, edges dark. Torus meshes (`offsets`: 6 a triangle, `period` > 0): corner k at
// vertex + period * offset, and each triangle also drawn shifted by the period where it sticks
// out of the square, clipped to it.
bool RenderMesh(const Outline& outline, const std::vector<double>& xy,
                const std::vector<int32_t>& triangles, const std::vector<int32_t>& offsets,
                double period, const Canvas& canvas, std::string* error);

// A surface session's mesh (3D vertices: 3 values a vertex in `xyz`, 3 indices a triangle) as a
// shaded orthographic view seen along `view` (the direction the eye looks in; any length but 0):
// each triangle flat-shaded by how squarely its normal faces the eye (either side), drawn far
// ones first (painter's order by mean depth), obtuse ones (obtuse.h's rule, in 3D: the same
// triangles the server's obtuse_count counts) red, the others grey, edges thin and dark. Fitted
// to the canvas with its aspect kept.
bool RenderSurfaceMesh(const std::vector<double>& xyz, const std::vector<int32_t>& triangles,
                       const std::array<double, 3>& view, const Canvas& canvas, std::string* error);

struct PlotText {
  std::string title;
  std::string x_label;
  std::string y_label;
};

// Bars of `counts` over equal bins of [lo, hi), with axes.
bool RenderHistogram(const PlotText& text, double lo, double hi, const std::vector<int64_t>& counts,
                     const Canvas& canvas, std::string* error);

// Two histograms over the same bins of [lo, hi) in one frame, as the paper's Figure 11 shows a
// mesh's angles before and after tuning: `before` as grey bars, `after` as blue bars over them,
// a red line at `mark` when it lies inside (90 degrees), and a legend naming them.
bool RenderHistogramComparison(const PlotText& text, double lo, double hi,
                               const std::vector<int64_t>& before, const std::string& before_label,
                               const std::vector<int64_t>& after, const std::string& after_label,
                               double mark, const Canvas& canvas, std::string* error);

// y against x as a polyline with axes; a dashed horizontal line at `reference_y` when it is
// finite (g = 1, for instance). Non-finite points are skipped.
bool RenderLinePlot(const PlotText& text, const std::vector<double>& x,
                    const std::vector<double>& y, double reference_y, const Canvas& canvas,
                    std::string* error);

// One named line of a plot (the name is drawn in a legend when not empty).
struct PlotSeries {
  std::string label;
  std::vector<double> x;
  std::vector<double> y;
};

// Several lines on one pair of axes, each in its own colour, with a legend.
bool RenderLinePlots(const PlotText& text, const std::vector<PlotSeries>& series,
                     double reference_y, const Canvas& canvas, std::string* error);

// A side x side row-major image (row 0 at the bottom: frequency b = -m), log10-scaled to grey
// between its smallest positive value (black, floored 6 decades under the top) and its largest
// value off the centre (white); the centre (f = 0, P = N) is drawn white.
bool RenderSpectrumImage(const PlotText& text, int side, const std::vector<float>& image,
                         const Canvas& canvas, std::string* error);

}  // namespace disktune

#endif  // DISKTUNE_CLIENT_RENDER_H_

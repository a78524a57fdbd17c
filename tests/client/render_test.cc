// The client's pictures read back: PNG size and content (red obtuse triangles present or not),
// SVG headers, the spectrum image's grey levels, outlines from WKT, and refused input; the red
// triangles follow the server's obtuse rule.
#include "client/render.h"

#include <cairo.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "server/engine/geometry/obtuse.h"

namespace disktune {
namespace {

std::string TempPath(const std::string& name) {
  return testing::TempDir() + "/render_test_" + std::to_string(getpid()) + "_" + name;
}

// A PNG read back with cairo.
class Png {
 public:
  explicit Png(const std::string& path)
      : surface_(cairo_image_surface_create_from_png(path.c_str())) {}
  ~Png() { cairo_surface_destroy(surface_); }
  bool ok() const { return cairo_surface_status(surface_) == CAIRO_STATUS_SUCCESS; }
  int width() const { return cairo_image_surface_get_width(surface_); }
  int height() const { return cairo_image_surface_get_height(surface_); }
  // 0xRRGGBB of pixel (x, y), y downwards.
  uint32_t at(int x, int y) const {
    cairo_surface_flush(surface_);
    const unsigned char* row =
        cairo_image_surface_get_data(surface_) + y * cairo_image_surface_get_stride(surface_);
    return reinterpret_cast<const uint32_t*>(row)[x] & 0xFFFFFF;
  }
  int64_t Count(bool (*test)(uint32_t)) const {
    int64_t n = 0;
    for (int y = 0; y < height(); ++y) {
      for (int x = 0; x < width(); ++x) n += test(at(x, y)) ? 1 : 0;
    }
    return n;
  }

 private:
  cairo_surface_t* surface_;
};

bool NotWhite(uint32_t c) { return c != 0xFFFFFF; }
bool Red(uint32_t c) { return (c >> 16) > 200 && ((c >> 8) & 0xFF) < 60 && (c & 0xFF) < 60; }

Canvas PngCanvas(const std::string& name, int width, int height) {
  return Canvas{TempPath(name), ImageFormat::kPng, width, height};
}

TEST(RenderTest, PackingPngHasTheRequestedSizeAndDisks) {
  const Canvas canvas = PngCanvas("packing.png", 320, 200);
  const Outline torus{1.0, {}};
  std::string error;
  ASSERT_TRUE(RenderPacking(torus, {0.5, 0.5, 0.02, 0.98}, {0.2, 0.2}, canvas, &error)) << error;
  const Png png(canvas.path);
  ASSERT_TRUE(png.ok());
  EXPECT_EQ(png.width(), 320);
  EXPECT_EQ(png.height(), 200);
  // The square is 176 px on a side; the first disk (radius 0.1 drawn) covers about
  // pi 17.6^2 = 970 px, the second's four wrapped quarters as much again.
  const int64_t drawn = png.Count(NotWhite);
  EXPECT_GT(drawn, 1500);
  EXPECT_LT(drawn, 320 * 200 / 2);
  EXPECT_NE(png.at(160, 100), 0xFFFFFFu);  // the centre of the first disk
}

TEST(RenderTest, ObtuseTrianglesAreRedAndAcuteOnesAreNot) {
  const Outline none;
  std::string error;
  const Canvas obtuse = PngCanvas("obtuse.png", 200, 200);
  ASSERT_TRUE(RenderMesh(none, {0, 0, 1, 0, 0.5, 0.15}, {0, 1, 2}, {}, 0, obtuse, &error)) << error;
  const Png with(obtuse.path);
  ASSERT_TRUE(with.ok());
  EXPECT_GT(with.Count(Red), 100);
  const Canvas acute = PngCanvas("acute.png", 200, 200);
  ASSERT_TRUE(RenderMesh(none, {0, 0, 1, 0, 0.5, 0.8}, {0, 1, 2}, {}, 0, acute, &error)) << error;
  const Png without(acute.path);
  ASSERT_TRUE(without.ok());
  EXPECT_EQ(without.Count(Red), 0);
  EXPECT_GT(without.Count(NotWhite), 1000);
}

// The angle at the origin of (0, 0), (1, 0), (-sin d, cos d) is 90 degrees plus d.
std::vector<double> RightAnglePlus(double degrees) {
  const double d = degrees * M_PI / 180;
  return {0, 0, 1, 0, -std::sin(d), std::cos(d)};
}

TEST(RenderTest, RedTrianglesAreThoseTheServerCountsObtuse) {
  // The server's rule (obtuse.h): above 90 degrees by more than 1e-9 degrees. The client's own
  // test (dot product below -1e-12 |u| |v|, about 90 + 5.7e-11 degrees) drew 90 + 1e-10 red.
  for (const double excess : {0.0, 1e-10, 5e-10}) {
    const std::vector<double> xy = RightAnglePlus(excess);
    EXPECT_FALSE(IsObtuseTriangle({xy[0], xy[1]}, {xy[2], xy[3]}, {xy[4], xy[5]})) << excess;
  }
  for (const double excess : {1e-8, 1e-3, 30.0}) {
    const std::vector<double> xy = RightAnglePlus(excess);
    EXPECT_TRUE(IsObtuseTriangle({xy[0], xy[1]}, {xy[2], xy[3]}, {xy[4], xy[5]})) << excess;
  }
  EXPECT_NEAR(CornerAngleDeg({0, 0}, {1, 0}, {0, 1}), 90, 1e-12);
  EXPECT_NEAR(CornerAngleDeg({0, 0}, {1, 0}, {-1, 0}), 180, 1e-12);

  const Outline none;
  std::string error;
  const Canvas almost = PngCanvas("almost_right.png", 200, 200);
  ASSERT_TRUE(RenderMesh(none, RightAnglePlus(1e-10), {0, 1, 2}, {}, 0, almost, &error)) << error;
  const Png right(almost.path);
  ASSERT_TRUE(right.ok());
  EXPECT_EQ(right.Count(Red), 0);
  EXPECT_GT(right.Count(NotWhite), 1000);
  const Canvas beyond = PngCanvas("beyond_right.png", 200, 200);
  ASSERT_TRUE(RenderMesh(none, RightAnglePlus(1e-8), {0, 1, 2}, {}, 0, beyond, &error)) << error;
  const Png obtuse(beyond.path);
  ASSERT_TRUE(obtuse.ok());
  EXPECT_GT(obtuse.Count(Red), 1000);
}

TEST(RenderTest, TorusTrianglesAreDrawnAcrossTheSquare) {
  // Vertex 1 at x = 0.2 used with offset (1, 0): the obtuse triangle (0.8, 0.4), (1.2, 0.4),
  // (0.95, 0.5) sticks out past x = 1, and that part shows at the left edge.
  const Outline torus{1.0, {}};
  const Canvas canvas = PngCanvas("torus_mesh.png", 220, 220);
  std::string error;
  ASSERT_TRUE(RenderMesh(torus, {0.8, 0.4, 0.2, 0.4, 0.95, 0.5}, {0, 1, 2}, {0, 0, 1, 0, 0, 0}, 1.0,
                         canvas, &error))
      << error;
  const Png png(canvas.path);
  ASSERT_TRUE(png.ok());
  // The square spans pixels 12..208 (196 px); y = 0.43 is pixel row 124, where the triangle
  // covers x in [0.845, 1.125]: pixels 12..36 (wrapped) and 178..208.
  const auto pixel = [&](double x) { return png.at(static_cast<int>(12 + x * 196), 124); };
  EXPECT_TRUE(Red(pixel(0.06))) << std::hex << pixel(0.06);
  EXPECT_TRUE(Red(pixel(0.9))) << std::hex << pixel(0.9);
  EXPECT_FALSE(Red(pixel(0.5)));
  EXPECT_FALSE(Red(pixel(0.3)));
}

TEST(RenderTest, SvgHasTheXmlHeaderAndTheRequestedSize) {
  const Canvas canvas{TempPath("plot.svg"), ImageFormat::kSvg, 640, 480};
  std::string error;
  ASSERT_TRUE(
      RenderLinePlot({"g(r)", "r / d_hex", "g"}, {0, 1, 2, 3}, {0, 2, 1.1, 1}, 1.0, canvas, &error))
      << error;
  std::ifstream in(canvas.path);
  std::stringstream text;
  text << in.rdbuf();
  const std::string svg = text.str();
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u) << svg.substr(0, 80);
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("width=\"640"), std::string::npos) << svg.substr(0, 300);
  EXPECT_NE(svg.find("height=\"480"), std::string::npos);
  EXPECT_NE(svg.find("<path"), std::string::npos);
}

TEST(RenderTest, HistogramAndLinePlotsDrawInTheirFrames) {
  std::string error;
  const Canvas bars = PngCanvas("hist.png", 400, 300);
  ASSERT_TRUE(RenderHistogram({"angles", "angle (deg)", "count"}, 0, 180, {0, 5, 10, 5, 0, 0}, bars,
                              &error))
      << error;
  const Png hist(bars.path);
  ASSERT_TRUE(hist.ok());
  EXPECT_EQ(hist.width(), 400);
  EXPECT_EQ(hist.height(), 300);
  // The tallest bar (bin 2 of 6, 60 to 90 degrees) reaches near the frame's top.
  const int x = static_cast<int>(70 + (75.0 / 180) * (400 - 90));
  EXPECT_NE(hist.at(x, 300 - 52 - 100), 0xFFFFFFu);
  EXPECT_EQ(hist.at(70 + (165.0 / 180) * 310, 300 - 52 - 100), 0xFFFFFFu);  // empty bin

  const Canvas line = PngCanvas("line.png", 300, 240);
  ASSERT_TRUE(RenderLinePlot({"power", "f", "P"}, {0.1, 0.5, 1.0}, {0.0, 0.2, 1.5}, std::nan(""),
                             line, &error))
      << error;
  const Png plot(line.path);
  ASSERT_TRUE(plot.ok());
  EXPECT_EQ(plot.width(), 300);
  EXPECT_GT(plot.Count(NotWhite), 500);
}

TEST(RenderTest, SpectrumImageIsLogGrey) {
  // 5 x 5 (m = 2): P = 1000 at (1, 0) and (-1, 0), 1 at (2, 2) and (-2, -2), 0 elsewhere.
  std::vector<float> image(25, 0);
  const auto at = [&](int a, int b) -> float& { return image[(b + 2) * 5 + (a + 2)]; };
  at(0, 0) = 50;
  at(1, 0) = at(-1, 0) = 1000;
  at(2, 2) = at(-2, -2) = 1;
  const Canvas canvas = PngCanvas("spectrum.png", 300, 300);
  std::string error;
  ASSERT_TRUE(RenderSpectrumImage({"spectrum", "a", "b"}, 5, image, canvas, &error)) << error;
  const Png png(canvas.path);
  ASSERT_TRUE(png.ok());
  EXPECT_EQ(png.width(), 300);
  // The square frame: 300 - 36 - 52 = 212 px, from x = (300 - 302) / 2 + 70 = 69, y = 36; a cell
  // is 42.4 px. Cell (a, b) centre: x = 69 + (a + 2.5) 42.4, y = 36 + (2 - b + 0.5) 42.4.
  const auto pixel = [&](int a, int b) {
    return png.at(static_cast<int>(69 + (a + 2.5) * 42.4), static_cast<int>(36 + (2.5 - b) * 42.4));
  };
  EXPECT_EQ(pixel(1, 0), 0xFFFFFFu);  // the top value: white
  EXPECT_EQ(pixel(0, 0), 0xFFFFFFu);  // the centre: white
  EXPECT_EQ(pixel(2, 2), 0x000000u);  // the smallest positive value: black
  EXPECT_EQ(pixel(0, 1), 0x000000u);  // zero: black
  EXPECT_EQ(pixel(-2, -2), pixel(2, 2));
}

TEST(RenderTest, RefusesBadInput) {
  std::string error;
  const Outline none;
  Canvas canvas = PngCanvas("bad.png", 8, 100);
  EXPECT_FALSE(RenderPacking(none, {0, 0}, {1}, canvas, &error));
  EXPECT_NE(error.find("16 to 8192"), std::string::npos);
  canvas.width = 100;
  EXPECT_FALSE(RenderPacking(none, {0, 0, 1, 1}, {1}, canvas, &error));
  EXPECT_FALSE(RenderMesh(none, {0, 0, 1, 0, 0, 1}, {0, 1, 3}, {}, 0, canvas, &error));
  EXPECT_FALSE(RenderMesh(none, {0, 0, 1, 0, 0, 1}, {0, 1, 2}, {0, 0}, 1, canvas, &error));
  EXPECT_FALSE(RenderSpectrumImage({}, 4, std::vector<float>(16, 1), canvas, &error));
  EXPECT_FALSE(RenderHistogram({}, 0, 1, {}, canvas, &error));
  canvas.path = "/nonexistent-dir/x.png";
  EXPECT_FALSE(RenderLinePlot({}, {0, 1}, {0, 1}, 1, canvas, &error));
  EXPECT_NE(error.find("cannot write"), std::string::npos) << error;
}

TEST(RenderTest, FormatsByExtension) {
  ImageFormat format;
  ASSERT_TRUE(ImageFormatForPath("a/b.SVG", &format));
  EXPECT_EQ(format, ImageFormat::kSvg);
  ASSERT_TRUE(ImageFormatForPath("b.png", &format));
  EXPECT_EQ(format, ImageFormat::kPng);
  EXPECT_FALSE(ImageFormatForPath("b.jpg", &format));
  EXPECT_FALSE(ImageFormatForPath("a.png/b", &format));
}

TEST(RenderTest, OutlinesAreReadByTheServersWktReader) {
  Outline outline;
  ASSERT_TRUE(
      ReadOutlineWkt("POLYGON ((0 0, 4 0, 4 4, 0 4, 0 0), (1 1, 1 2, 2 2))", &outline).ok());
  EXPECT_EQ(outline.torus_side, 0);
  ASSERT_EQ(outline.rings.size(), 2u);
  EXPECT_EQ(outline.rings[0], (std::vector<double>{0, 0, 4, 0, 4, 4, 0, 4}));  // closing one out
  EXPECT_EQ(outline.rings[1], (std::vector<double>{1, 1, 1, 2, 2, 2}));
  ASSERT_TRUE(ReadOutlineWkt("multipolygon (((0 0, 1 0, 0 1)), ((5 5, 6 5, 5 6)))", &outline).ok());
  EXPECT_EQ(outline.rings.size(), 2u);
  EXPECT_FALSE(ReadOutlineWkt("POLYGON ((0 0, 1 x, 0 1))", &outline).ok());
  EXPECT_FALSE(ReadOutlineWkt("POLYGON EMPTY", &outline).ok());
  // Refused by the server, so never a session's domain; the client's own reader took these
  // (every innermost parenthesised list was a ring).
  EXPECT_FALSE(ReadOutlineWkt("LINESTRING (0 0, 1 0, 1 1)", &outline).ok());
  EXPECT_FALSE(ReadOutlineWkt("POLYGON ((0 0, 1 0, 0 1)) trailing", &outline).ok());
  EXPECT_FALSE(ReadOutlineWkt("POLYGON ((0 0 0, 1 0 0, 0 1 0))", &outline).ok());
}

// Surface meshes (issue 13): a shaded orthographic view. An octahedron (all angles 60) has no
// red; a mesh with an obtuse triangle has red where it is; the nearer of two overlapping
// triangles is the one seen (painter's order), from either side.
TEST(RenderTest, SurfaceMeshIsShadedAndObtuseTrianglesAreRed) {
  std::string error;
  const std::vector<double> octahedron = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1};
  const std::vector<int32_t> faces = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4,
                                      2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
  const Canvas acute = PngCanvas("surface_acute.png", 200, 160);
  ASSERT_TRUE(RenderSurfaceMesh(octahedron, faces, {1, -0.7, -0.4}, acute, &error)) << error;
  const Png shaded(acute.path);
  ASSERT_TRUE(shaded.ok());
  EXPECT_EQ(shaded.width(), 200);
  EXPECT_EQ(shaded.height(), 160);
  EXPECT_GT(shaded.Count(NotWhite), 5000);
  EXPECT_EQ(shaded.Count(Red), 0);
  // Flat shading: faces turned differently to the eye get different greys.
  const auto grey = [](uint32_t c) { return c != 0xFFFFFF && (c >> 16) == (c & 0xFF); };
  std::set<uint32_t> greys;
  for (int y = 0; y < shaded.height(); y += 2) {
    for (int x = 0; x < shaded.width(); x += 2) {
      if (grey(shaded.at(x, y))) greys.insert(shaded.at(x, y));
    }
  }
  EXPECT_GE(greys.size(), 3u);

  // Two overlapping triangles in the planes z = 0 (acute) and z = 1 (obtuse, nearer from +z).
  const std::vector<double> two = {-1, -1, 0, 1, -1, 0, 0, 1,   0,   // acute
                                   -1, 0,  1, 1, 0,  1, 0, 0.1, 1};  // obtuse, about 168 degrees
  const std::vector<int32_t> both = {0, 1, 2, 3, 4, 5};
  const Canvas front = PngCanvas("surface_front.png", 200, 200);
  ASSERT_TRUE(RenderSurfaceMesh(two, both, {0, 0, -1}, front, &error)) << error;
  const Png from_front(front.path);
  ASSERT_TRUE(from_front.ok());
  EXPECT_GT(from_front.Count(Red), 100);
  // (0, 0.02) in the world is on both triangles: the obtuse one in front.
  const auto centre = [](const Png& png) { return png.at(png.width() / 2, png.height() / 2 - 2); };
  EXPECT_TRUE(Red(centre(from_front))) << std::hex << centre(from_front);
  const Canvas back = PngCanvas("surface_back.png", 200, 200);
  ASSERT_TRUE(RenderSurfaceMesh(two, both, {0, 0, 1}, back, &error)) << error;
  const Png from_back(back.path);
  ASSERT_TRUE(from_back.ok());
  EXPECT_GT(from_back.Count(Red), 0);  // the obtuse one's tips stick out past the acute one
  EXPECT_FALSE(Red(centre(from_back))) << std::hex << centre(from_back);

  EXPECT_FALSE(RenderSurfaceMesh(two, {0, 1, 9}, {0, 0, -1}, front, &error));
  EXPECT_NE(error.find("vertex 9"), std::string::npos) << error;
  EXPECT_FALSE(RenderSurfaceMesh(two, both, {0, 0, 0}, front, &error));
  EXPECT_FALSE(RenderSurfaceMesh({1, 2}, {}, {0, 0, 1}, front, &error));
}

}  // namespace
}  // namespace disktune

// Meshes, exports, analysis and pictures through the real CLI and disktuned.
#include <cairo.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "disktune/v1/packing_service.pb.h"
#include "gmock/gmock.h"
#include "google/protobuf/util/json_util.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "tests/integration/integration_test_util.h"

namespace disktune::integration {
namespace {

// The rings of kWkt, for the conformity check of the exported mesh.
const std::vector<std::vector<std::pair<double, double>>> kRings = {
    {{0, 0}, {3, 0}, {3, 1}, {1.2, 1}, {1, 3}, {0, 3}},
    {{0.3, 0.3}, {0.8, 0.3}, {0.8, 0.8}, {0.3, 0.8}}};

TEST_F(DisktuneTest, ConformingPolygonMeshFollowsTheBoundaryAfterTune) {
  const fs::path wkt = Dir() / "l_conforming.wkt";
  WriteText(wkt, kWkt);
  const RunResult create = Run({"create", "--domain-wkt", wkt.string(), "--radius", "0.05",
                                "--conform-boundary", "--seed", "3", "--id", "conforming"});
  ASSERT_EQ(create.exit_code, 0) << create.err;
  EXPECT_THAT(create.err, ::testing::ContainsRegex("pinned on the boundary"));
  const RunResult got = Run({"get", "conforming", "--json"});
  ASSERT_EQ(got.exit_code, 0) << got.err;
  EXPECT_THAT(got.out, HasSubstr("\"boundary_conforming\": true"));
  const double pinned = JsonNumber(got.out, "pinned_disk_count");
  EXPECT_GT(pinned, 10);
  const RunResult tune = Run({"tune", "conforming", "--target", "0.7", "--json"});
  ASSERT_EQ(tune.exit_code, 0) << tune.err;
  const fs::path obj = Dir() / "conforming.obj";
  const RunResult mesh = Run({"mesh", "conforming", "--out", obj.string()});
  ASSERT_EQ(mesh.exit_code, 0) << mesh.err;

  // Read the OBJ back: vertices and 1-based faces.
  std::vector<std::pair<double, double>> v;
  std::set<std::pair<int, int>> edges;
  double area = 0;
  std::istringstream in(ReadText(obj));
  for (std::string line; std::getline(in, line);) {
    std::istringstream fields(line);
    std::string tag;
    fields >> tag;
    if (tag == "v") {
      double x, y;
      fields >> x >> y;
      v.emplace_back(x, y);
    } else if (tag == "f") {
      int a, b, c;
      fields >> a >> b >> c;
      --a, --b, --c;
      edges.insert(std::minmax(a, b));
      edges.insert(std::minmax(b, c));
      edges.insert(std::minmax(c, a));
      area += ((v[b].first - v[a].first) * (v[c].second - v[a].second) -
               (v[b].second - v[a].second) * (v[c].first - v[a].first)) /
              2;
    }
  }
  ASSERT_FALSE(edges.empty());
  // Along every ring, the vertices on its edges in order: each consecutive pair is a mesh edge.
  int on_boundary = 0, checked = 0, missing = 0;
  double polygon_area = 0;
  for (size_t ring = 0; ring < kRings.size(); ++ring) {
    const auto& r = kRings[ring];
    std::vector<int> chain;
    for (size_t k = 0; k < r.size(); ++k) {
      const auto [ax, ay] = r[k];
      const auto [bx, by] = r[(k + 1) % r.size()];
      polygon_area += (ring == 0 ? 1 : -1) * (ax * by - bx * ay) / 2;
      const double len = std::hypot(bx - ax, by - ay);
      std::vector<std::pair<double, int>> along;
      for (size_t i = 0; i < v.size(); ++i) {
        const double ux = v[i].first - ax, uy = v[i].second - ay;
        const double t = (ux * (bx - ax) + uy * (by - ay)) / len;
        const double off = (ux * (by - ay) - uy * (bx - ax)) / len;
        if (std::abs(off) <= 1e-12 && t >= -1e-12 && t <= len + 1e-12) {
          along.emplace_back(t, static_cast<int>(i));
        }
      }
      std::sort(along.begin(), along.end());
      for (const auto& [t, i] : along) {
        if (chain.empty() || v[chain.back()] != v[i]) chain.push_back(i);
      }
    }
    if (chain.size() > 1 && v[chain.back()] == v[chain.front()]) chain.pop_back();
    on_boundary += static_cast<int>(chain.size());
    for (size_t k = 0; k < chain.size(); ++k) {
      ++checked;
      missing += edges.count(std::minmax(chain[k], chain[(k + 1) % chain.size()])) == 0;
    }
  }
  EXPECT_EQ(on_boundary, static_cast<int>(pinned));  // the pinned disks, all still there
  EXPECT_GT(checked, 10);
  EXPECT_EQ(missing, 0);
  EXPECT_NEAR(area, polygon_area, 1e-9 * polygon_area);

  const RunResult torus =
      Run({"create", "--domain", "torus", "--side", "1", "--radius", "0.05", "--conform-boundary"});
  EXPECT_EQ(torus.exit_code, 1);
  EXPECT_THAT(torus.err, HasSubstr("INVALID_ARGUMENT"));
  EXPECT_THAT(torus.err, HasSubstr("boundary_conforming needs a polygon domain"));
}

// The vertices and faces of an OBJ file with "v x y z" and 1-based "f a b c" lines.
struct ObjMesh {
  std::vector<double> xy;
  std::vector<int64_t> faces;  // 0-based, 3 a face
  int64_t bad_lines = 0;
};

ObjMesh ReadObj(const fs::path& path) {
  ObjMesh mesh;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream fields(line);
    std::string tag;
    fields >> tag;
    if (tag == "v") {
      double x = 0, y = 0, z = 1;
      if (!(fields >> x >> y >> z) || z != 0) ++mesh.bad_lines;
      mesh.xy.push_back(x);
      mesh.xy.push_back(y);
    } else if (tag == "f") {
      int64_t a = 0, b = 0, c = 0;
      if (!(fields >> a >> b >> c)) ++mesh.bad_lines;
      for (const int64_t v : {a, b, c}) mesh.faces.push_back(v - 1);
    } else {
      ++mesh.bad_lines;
    }
  }
  return mesh;
}

TEST_F(DisktuneTest, MeshExportsReadBackAndAnalyzeJsonParses) {
  const double r = 0.02;
  ASSERT_EQ(Run({"create", "--domain", "torus", "--side", "1", "--radius", "0.02", "--seed", "5",
                 "--id", "meshed"})
                .exit_code,
            0);
  const RunResult mesh_json = Run({"mesh", "meshed", "--json"});
  ASSERT_EQ(mesh_json.exit_code, 0) << mesh_json.err;
  disktune::v1::MeshChunk header;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(mesh_json.out, &header).ok())
      << mesh_json.out;
  const int64_t n = header.vertex_count();
  EXPECT_GT(n, 1500);
  EXPECT_EQ(header.triangle_count(), 2 * n);
  EXPECT_EQ(header.quality().triangle_count(), 2 * n);
  EXPECT_GE(header.quality().min_angle_deg(), 30 - 1e-6);  // edges >= r, circumradii <= r
  EXPECT_LE(header.quality().max_angle_deg(), 120 + 1e-6);
  EXPECT_EQ(header.reference().hausdorff_percent(), 0);
  EXPECT_EQ(header.triangles_size(), 0);

  const fs::path obj = Dir() / "meshed.obj";
  const RunResult written = Run({"mesh", "meshed", "--out", obj.string()});
  ASSERT_EQ(written.exit_code, 0) << written.err;
  EXPECT_THAT(written.out, HasSubstr("min"));
  const ObjMesh mesh = ReadObj(obj);
  EXPECT_EQ(mesh.bad_lines, 0);
  const int64_t vertices = static_cast<int64_t>(mesh.xy.size() / 2);
  ASSERT_EQ(static_cast<int64_t>(mesh.faces.size()), 3 * 2 * n);
  // The session's disks, then shifted copies for the triangles across the square.
  EXPECT_GT(vertices, n);
  EXPECT_THAT(written.err, HasSubstr("wrote " + std::to_string(vertices) + " vertices and " +
                                     std::to_string(2 * n) + " triangles"));
  // Unwrapped: every face is a small counter-clockwise triangle (edges in [r, 2r]).
  int64_t bad_faces = 0;
  for (size_t f = 0; f < mesh.faces.size(); f += 3) {
    const int64_t a = mesh.faces[f], b = mesh.faces[f + 1], c = mesh.faces[f + 2];
    if (std::min({a, b, c}) < 0 || std::max({a, b, c}) >= vertices) {
      ++bad_faces;
      continue;
    }
    const auto x = [&](int64_t v) { return mesh.xy[2 * v]; };
    const auto y = [&](int64_t v) { return mesh.xy[2 * v + 1]; };
    const double cross = (x(b) - x(a)) * (y(c) - y(a)) - (y(b) - y(a)) * (x(c) - x(a));
    const double longest =
        std::max({std::hypot(x(b) - x(a), y(b) - y(a)), std::hypot(x(c) - x(b), y(c) - y(b)),
                  std::hypot(x(a) - x(c), y(a) - y(c))});
    if (!(cross > 0) || longest > 2 * r * (1 + 1e-9)) ++bad_faces;
  }
  EXPECT_EQ(bad_faces, 0);

  // OFF, VTK and PLY carry the same counts in their headers.
  const fs::path off = Dir() / "meshed.off";
  ASSERT_EQ(Run({"mesh", "meshed", "--out", off.string()}).exit_code, 0);
  std::ifstream off_in(off);
  std::string magic;
  int64_t off_vertices = 0, off_faces = 0, off_edges = -1;
  off_in >> magic >> off_vertices >> off_faces >> off_edges;
  EXPECT_EQ(magic, "OFF");
  EXPECT_EQ(off_vertices, vertices);
  EXPECT_EQ(off_faces, 2 * n);
  const fs::path vtk = Dir() / "meshed.vtk";
  ASSERT_EQ(Run({"mesh", "meshed", "--out", vtk.string()}).exit_code, 0);
  const std::string vtk_text = ReadText(vtk);
  EXPECT_THAT(vtk_text,
              HasSubstr("DATASET POLYDATA\nPOINTS " + std::to_string(vertices) + " double\n"));
  EXPECT_THAT(vtk_text, HasSubstr("\nPOLYGONS " + std::to_string(2 * n) + " " +
                                  std::to_string(8 * n) + "\n"));
  const fs::path ply = Dir() / "meshed.ply";
  ASSERT_EQ(Run({"mesh", "meshed", "--out", ply.string()}).exit_code, 0);
  const std::string ply_text = ReadText(ply);
  EXPECT_THAT(ply_text, HasSubstr("\nelement vertex " + std::to_string(vertices) + "\n"));
  EXPECT_THAT(ply_text, HasSubstr("\nelement face " + std::to_string(2 * n) + "\n"));
  const RunResult bad_ext = Run({"mesh", "meshed", "--out", (Dir() / "x.stl").string()});
  EXPECT_EQ(bad_ext.exit_code, 2);
  EXPECT_THAT(bad_ext.err, HasSubstr(".obj, .off, .ply or .vtk"));

  const fs::path csv = Dir() / "power.csv";
  const RunResult analyze = Run({"analyze", "meshed", "--json", "--csv", csv.string()});
  ASSERT_EQ(analyze.exit_code, 0) << analyze.err;
  disktune::v1::Analysis analysis;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(analyze.out, &analysis).ok())
      << analyze.out;
  EXPECT_EQ(analysis.disk_count(), n);
  EXPECT_LT(analysis.low_frequency_power(), 0.1);
  EXPECT_GE(analysis.peak_frequency(), 0.9);
  EXPECT_LE(analysis.peak_frequency(), 1.4);
  EXPECT_LT(analysis.psi6_global(), 0.05);
  std::ifstream csv_in(csv);
  std::string line;
  ASSERT_TRUE(std::getline(csv_in, line));
  EXPECT_EQ(line, "frequency,power,anisotropy_db");
  int rows = 0;
  while (std::getline(csv_in, line)) ++rows;
  EXPECT_EQ(rows, analysis.frequency_size());
  EXPECT_GT(rows, 50);

  const RunResult missing = Run({"mesh", "absent"});
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_THAT(missing.err, HasSubstr("error: NOT_FOUND"));
}

// A PNG read back with cairo: its size, and how many pixels pass a colour test.
struct PngPixels {
  int width = 0, height = 0;
  int64_t not_white = 0, red = 0;
};

bool ReadPng(const fs::path& path, PngPixels* out) {
  cairo_surface_t* surface = cairo_image_surface_create_from_png(path.c_str());
  const bool ok = cairo_surface_status(surface) == CAIRO_STATUS_SUCCESS;
  if (ok) {
    cairo_surface_flush(surface);
    out->width = cairo_image_surface_get_width(surface);
    out->height = cairo_image_surface_get_height(surface);
    const unsigned char* data = cairo_image_surface_get_data(surface);
    const int stride = cairo_image_surface_get_stride(surface);
    for (int y = 0; y < out->height; ++y) {
      const uint32_t* row = reinterpret_cast<const uint32_t*>(data + y * stride);
      for (int x = 0; x < out->width; ++x) {
        const uint32_t c = row[x] & 0xFFFFFF;
        out->not_white += c != 0xFFFFFF;
        out->red += (c >> 16) > 200 && ((c >> 8) & 0xFF) < 60 && (c & 0xFF) < 60;
      }
    }
  }
  cairo_surface_destroy(surface);
  return ok;
}

TEST_F(DisktuneTest, RenderDrawsEveryFigureOfATorusAndAPolygonSession) {
  ASSERT_EQ(Run({"create", "--domain", "torus", "--side", "1", "--radius", "0.02", "--seed", "9",
                 "--id", "drawn-torus"})
                .exit_code,
            0);
  const fs::path wkt = Dir() / "render_shape.wkt";
  WriteText(wkt, kWkt);
  const RunResult polygon = Run({"create", "--domain-wkt", wkt.string(), "--radius", "0.05",
                                 "--seed", "2", "--id", "drawn-polygon"});
  ASSERT_EQ(polygon.exit_code, 0) << polygon.err;
  const std::vector<std::string> everything = {"packing",    "mesh",     "angles", "power",
                                               "anisotropy", "spectrum", "rdf"};
  for (const std::string& what : everything) {
    SCOPED_TRACE(what);
    const fs::path png = Dir() / ("torus_" + what + ".png");
    const RunResult torus = Run({"render", "drawn-torus", "--what", what, "--out", png.string(),
                                 "--width", "400", "--height", "300"});
    ASSERT_EQ(torus.exit_code, 0) << torus.err;
    EXPECT_THAT(torus.err, HasSubstr("wrote the " + what + " picture (400 x 300)"));
    PngPixels pixels;
    ASSERT_TRUE(ReadPng(png, &pixels));
    EXPECT_EQ(pixels.width, 400);
    EXPECT_EQ(pixels.height, 300);
    EXPECT_GT(pixels.not_white, 2000);
    // MPS meshes have obtuse triangles (angles up to 120 degrees), drawn red; nothing else is.
    if (what == "mesh") {
      EXPECT_GT(pixels.red, 200);
    } else {
      EXPECT_EQ(pixels.red, 0);
    }

    const fs::path poly_png = Dir() / ("polygon_" + what + ".png");
    const RunResult poly =
        Run({"render", "drawn-polygon", "--what", what, "--out", poly_png.string()});
    if (what == "power" || what == "anisotropy" || what == "spectrum") {
      EXPECT_EQ(poly.exit_code, 1);
      EXPECT_THAT(poly.err, HasSubstr("error: FAILED_PRECONDITION: no " + what));
      EXPECT_THAT(poly.err, HasSubstr("periodic square"));
      EXPECT_FALSE(fs::exists(poly_png));
      continue;
    }
    ASSERT_EQ(poly.exit_code, 0) << poly.err;
    ASSERT_TRUE(ReadPng(poly_png, &pixels));
    EXPECT_EQ(pixels.width, 800);
    EXPECT_EQ(pixels.height, what == "packing" || what == "mesh" ? 800 : 500);
    EXPECT_GT(pixels.not_white, 2000);
  }

  const fs::path svg = Dir() / "torus_mesh.svg";
  ASSERT_EQ(
      Run({"render", "drawn-torus", "--what", "mesh", "--out", svg.string(), "--width", "640"})
          .exit_code,
      0);
  const std::string svg_text = ReadText(svg);
  EXPECT_EQ(svg_text.rfind("<?xml", 0), 0u);
  EXPECT_THAT(svg_text, HasSubstr("<svg"));
  EXPECT_THAT(svg_text, HasSubstr("width=\"640px\" height=\"640px\""));
  EXPECT_THAT(svg_text, HasSubstr("rgb(100%,0%,0%)"));  // the obtuse triangles' red

  const RunResult bad_ext =
      Run({"render", "drawn-torus", "--what", "mesh", "--out", (Dir() / "x.jpg").string()});
  EXPECT_EQ(bad_ext.exit_code, 2);
  EXPECT_THAT(bad_ext.err, HasSubstr("--out must name a .svg or .png file"));
  const RunResult bad_what =
      Run({"render", "drawn-torus", "--what", "histogram", "--out", (Dir() / "x.png").string()});
  EXPECT_EQ(bad_what.exit_code, 2);
  const RunResult missing =
      Run({"render", "nope", "--what", "packing", "--out", (Dir() / "x.png").string()});
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_THAT(missing.err, HasSubstr("error: NOT_FOUND"));

  // analyze --rdf-csv: g = 0 below the conflict distance r / d_hex.
  const fs::path rdf_csv = Dir() / "rdf.csv";
  const RunResult analyze = Run({"analyze", "drawn-torus", "--rdf-csv", rdf_csv.string(),
                                 "--rdf-bins", "40", "--max-frequency", "10"});
  ASSERT_EQ(analyze.exit_code, 0) << analyze.err;
  EXPECT_THAT(analyze.out, HasSubstr("g(r):"));
  std::ifstream rdf_in(rdf_csv);
  std::string line;
  std::getline(rdf_in, line);
  EXPECT_EQ(line, "distance,g");
  int rows = 0;
  while (std::getline(rdf_in, line)) {
    double distance = 0, g = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf", &distance, &g), 2) << line;
    if (distance < 0.5) {
      EXPECT_EQ(g, 0) << line;  // r / d_hex is about 0.78 for MPS
    }
    ++rows;
  }
  EXPECT_EQ(rows, 40);
}

}  // namespace
}  // namespace disktune::integration

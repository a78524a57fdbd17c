// Surface sessions through the real CLI and disktuned (issue 13), on models of Debian's
// libcgal-demo (data/meshes/ of its data.tar.gz, extracted into the build folder at build time by
// tests/integration/CMakeLists.txt; never committed, never downloaded).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/integration/integration_test_util.h"

namespace disktune::integration {
namespace {

fs::path Model(const std::string& name) { return fs::path(DISKTUNE_CGAL_MESHES_DIR) / name; }

struct ModelCase {
  std::string file;
  std::string radius;
  double min_disks, max_disks;
};

TEST_F(DisktuneTest, SurfaceModelsCreateStatsAndPoints) {
  // About 4,000 disks on the elephant, 10,000 on homer and 7,400 on elk.
  for (const ModelCase& m :
       {ModelCase{"elephant.off", "0.015", 3000, 5500},
        ModelCase{"homer.off", "0.008", 9000, 11500}, ModelCase{"elk.off", "2.5", 6500, 8500}}) {
    SCOPED_TRACE(m.file);
    ASSERT_TRUE(fs::exists(Model(m.file))) << Model(m.file) << " is missing: install libcgal-demo "
                                           << "(deploy/install-deps.sh) and rebuild";
    const std::string id = "surface-" + m.file.substr(0, m.file.find('.'));
    const RunResult create = Run({"create", "--domain-mesh", Model(m.file).string(), "--radius",
                                  m.radius, "--seed", "5", "--id", id});
    ASSERT_EQ(create.exit_code, 0) << create.err;
    EXPECT_EQ(create.out, "sessions/" + id + "\n");
    EXPECT_THAT(create.err, HasSubstr("conflict-free, maximal"));
    const RunResult stats = Run({"--json", "stats", id});
    ASSERT_EQ(stats.exit_code, 0) << stats.err;
    ExpectVerifiedStatsJson(stats.out);
    const double disks = JsonNumber(stats.out, "disk_count");
    EXPECT_GT(disks, m.min_disks);
    EXPECT_LT(disks, m.max_disks);
    EXPECT_GT(JsonNumber(stats.out, "density"), 0.45);
    EXPECT_LT(JsonNumber(stats.out, "density"), 0.65);

    const fs::path csv = Dir() / (id + ".csv");
    const RunResult points = Run({"points", id, "--out", csv.string()});
    ASSERT_EQ(points.exit_code, 0) << points.err;
    std::ifstream in(csv);
    std::string line;
    std::getline(in, line);
    EXPECT_EQ(line, "x,y,z,radius");
    int64_t rows = 0;
    while (std::getline(in, line)) {
      ++rows;
      if (rows == 1) {
        EXPECT_EQ(std::count(line.begin(), line.end(), ','), 3) << line;
      }
    }
    EXPECT_EQ(rows, static_cast<int64_t>(disks));

    // The restricted Delaunay mesh, in 3D, a 2-manifold of the input's topology on all three:
    // homer's and elk's thin parts (thinner than r) too, each restricted cell keeping only its
    // piece connected to its centre.
    const fs::path obj = Dir() / (id + ".obj");
    const RunResult mesh = Run({"mesh", id, "--out", obj.string()});
    ASSERT_EQ(mesh.exit_code, 0) << mesh.err;
    std::ifstream in_obj(obj);
    std::string first_line, vertex_line;
    std::getline(in_obj, first_line);
    std::getline(in_obj, vertex_line);
    EXPECT_THAT(first_line, HasSubstr(std::to_string(static_cast<int64_t>(disks)) + " vertices"));
    EXPECT_EQ(std::count(vertex_line.begin(), vertex_line.end(), ' '), 3) << vertex_line;
    EXPECT_THAT(vertex_line, ::testing::Not(::testing::EndsWith(" 0"))) << vertex_line;
    // Closed: 2 V - 2 chi triangles (chi = V - E + F and 3 F = 2 E), with the input's chi:
    // elephant -4, homer 2, elk 0 (GetMesh refuses any other).
    const int64_t chi = m.file == "elephant.off" ? -4 : m.file == "homer.off" ? 2 : 0;
    int64_t faces = 0;
    for (std::string row; std::getline(in_obj, row);) faces += row.rfind("f ", 0) == 0 ? 1 : 0;
    EXPECT_EQ(faces, 2 * static_cast<int64_t>(disks) - 2 * chi);
    // Untuned: the comparison with the initial centres finds nothing changed.
    const std::string count = std::to_string(static_cast<int64_t>(disks));
    EXPECT_THAT(mesh.out, HasSubstr("vertices " + count + " -> " + count +
                                    " (+0.000 %); Hausdorff 0.0000 %, RMS 0.0000 %"));
    // Analyze: g(r) over every disk of the closed surface, zero below r, the local psi6 only.
    const RunResult analyze = Run({"analyze", id});
    ASSERT_EQ(analyze.exit_code, 0) << analyze.err;
    EXPECT_THAT(analyze.out, HasSubstr("(no global psi6 on a surface)"));
    EXPECT_THAT(analyze.out, HasSubstr(count + " reference disks)"));
    EXPECT_THAT(analyze.out, ::testing::Not(HasSubstr("zero below 0.000 d_hex")));
    EXPECT_THAT(analyze.out, HasSubstr("this session's domain is a surface"));
    // The shaded view of it, obtuse triangles red (the client tests check the picture).
    const fs::path png = Dir() / (id + ".png");
    const RunResult render = Run({"render", id, "--what", "mesh", "--out", png.string(), "--width",
                                  "300", "--view", "1,-0.5,-1"});
    ASSERT_EQ(render.exit_code, 0) << render.err;
    EXPECT_GT(fs::file_size(png), 1000u);

    // A phase not carried to surfaces: a clear refusal, the session intact.
    const RunResult tune = Run({"tune", id, "--target", "0.6", "--phase", "inject_crystal_growth"});
    EXPECT_EQ(tune.exit_code, 1);
    EXPECT_THAT(tune.err, HasSubstr("UNIMPLEMENTED"));
    EXPECT_THAT(tune.err, HasSubstr("crystal growth is not carried to surfaces"));
    const RunResult again = Run({"--json", "stats", id});
    ASSERT_EQ(again.exit_code, 0) << again.err;
    EXPECT_EQ(JsonNumber(again.out, "disk_count"), disks);
    EXPECT_EQ(Run({"delete", id}).exit_code, 0);
  }
}

// Variable sizing through the CLI (issue 13): the elephant with one radius per vertex,
// r(v) = r0 (1 + 0.5 (z - zmin) / (zmax - zmin)), from a --vertex-radii file; its stats verified,
// its points carrying their radii, its mesh served, non-obtuse tuning through the real server
// (verified, fewer obtuse triangles, radii within the sizing's extremes);
// a wrong count, a bad number and --radius beside it refused by the client, a steep sizing by the
// server with the triangle.
TEST_F(DisktuneTest, SurfaceVariableSizingFromAVertexRadiiFile) {
  const fs::path model = Model("elephant.off");
  ASSERT_TRUE(fs::exists(model)) << model << " is missing: install libcgal-demo";
  // The OFF's vertices (no comments in the elephant): "OFF", "V F E", then V lines of x y z.
  std::ifstream off(model);
  std::string magic;
  int64_t vertices = 0, faces = 0, edges = 0;
  off >> magic >> vertices >> faces >> edges;
  ASSERT_EQ(magic, "OFF");
  std::vector<double> z(static_cast<size_t>(vertices));
  for (double& value : z) {
    double x, y;
    off >> x >> y >> value;
  }
  const double lo = *std::min_element(z.begin(), z.end());
  const double hi = *std::max_element(z.begin(), z.end());
  const double r0 = 0.015;  // 0.5 r0 / (hi - lo) is far below 1
  std::ostringstream text;
  text.precision(17);
  text << "# elephant radii\n";
  double r_min = 1e300, r_max = 0;
  for (const double value : z) {
    const double r = r0 * (1 + 0.5 * (value - lo) / (hi - lo));
    r_min = std::min(r_min, r), r_max = std::max(r_max, r);
    text << r << "\n";
  }
  const fs::path radii = Dir() / "elephant-radii.txt";
  WriteText(radii, text.str());
  const RunResult create = Run({"create", "--domain-mesh", model.string(), "--vertex-radii",
                                radii.string(), "--seed", "5", "--id", "var-elephant"});
  ASSERT_EQ(create.exit_code, 0) << create.err;
  EXPECT_EQ(create.out, "sessions/var-elephant\n");
  EXPECT_THAT(create.err, HasSubstr("conflict-free, maximal"));
  const RunResult stats = Run({"--json", "stats", "var-elephant"});
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  ExpectVerifiedStatsJson(stats.out);
  const double disks = JsonNumber(stats.out, "disk_count");
  EXPECT_GT(disks, 1500);  // fewer than the 3,790 of r = 0.015 uniform
  EXPECT_LT(disks, 3790);
  // Points: x,y,z,radius with each disk's own radius.
  const fs::path csv = Dir() / "var-elephant.csv";
  ASSERT_EQ(Run({"points", "var-elephant", "--out", csv.string()}).exit_code, 0);
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "x,y,z,radius");
  int64_t rows = 0;
  double seen_min = 1e300, seen_max = 0;
  while (std::getline(in, line)) {
    ++rows;
    const double r = std::stod(line.substr(line.rfind(',') + 1));
    seen_min = std::min(seen_min, r), seen_max = std::max(seen_max, r);
  }
  EXPECT_EQ(rows, static_cast<int64_t>(disks));
  EXPECT_GE(seen_min, r_min * (1 - 1e-12));
  EXPECT_LE(seen_max, r_max * (1 + 1e-12));
  EXPECT_GT(seen_max, 1.3 * seen_min);
  // Tune (non-obtuse) through the real server: every revision verified, fewer obtuse triangles,
  // the radii still within the sizing's extremes.
  const RunResult before = Run({"--json", "mesh", "var-elephant"});
  ASSERT_EQ(before.exit_code, 0) << before.err;
  const double obtuse_before = JsonNumber(before.out, "obtuse_count");
  EXPECT_GT(obtuse_before, 100);
  const RunResult tune = Run({"tune", "var-elephant", "--non-obtuse"});
  ASSERT_EQ(tune.exit_code, 0) << tune.err;
  EXPECT_THAT(tune.out, HasSubstr("conflict-free:       yes"));
  EXPECT_THAT(tune.out, HasSubstr("maximal:             yes"));
  const RunResult again = Run({"--json", "stats", "var-elephant"});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  ExpectVerifiedStatsJson(again.out);
  EXPECT_GT(JsonNumber(again.out, "revision"), 1);
  const RunResult after = Run({"--json", "mesh", "var-elephant"});
  ASSERT_EQ(after.exit_code, 0) << after.err;
  EXPECT_LT(JsonNumber(after.out, "obtuse_count"), obtuse_before);
  EXPECT_EQ(JsonNumber(after.out, "vertex_count"), JsonNumber(again.out, "disk_count"));
  const fs::path tuned_csv = Dir() / "var-elephant-tuned.csv";
  ASSERT_EQ(Run({"points", "var-elephant", "--out", tuned_csv.string()}).exit_code, 0);
  std::ifstream tuned_in(tuned_csv);
  std::getline(tuned_in, line);
  while (std::getline(tuned_in, line)) {
    const double r = std::stod(line.substr(line.rfind(',') + 1));
    EXPECT_GE(r, r_min * (1 - 1e-12));
    EXPECT_LE(r, r_max * (1 + 1e-12));
  }
  const RunResult get = Run({"get", "var-elephant"});
  ASSERT_EQ(get.exit_code, 0) << get.err;
  EXPECT_THAT(get.out, HasSubstr("per vertex (2775 radii), r in ["));
  const RunResult list = Run({"list"});
  ASSERT_EQ(list.exit_code, 0) << list.err;
  EXPECT_THAT(list.out, HasSubstr("per vertex r in ["));
  EXPECT_EQ(Run({"delete", "var-elephant"}).exit_code, 0);

  // The client: a wrong count, a bad number, --radius beside it (usage errors, exit 2).
  const fs::path short_file = Dir() / "short-radii.txt";
  WriteText(short_file, "0.01 0.01\n");
  const RunResult count =
      Run({"create", "--domain-mesh", model.string(), "--vertex-radii", short_file.string()});
  EXPECT_EQ(count.exit_code, 2);
  EXPECT_THAT(count.err, HasSubstr("short-radii.txt: holds 2 radii; the mesh has 2775 vertices"));
  const fs::path bad_file = Dir() / "bad-radii.txt";
  WriteText(bad_file, "0.01\n0.01\nzero\n");
  const RunResult bad =
      Run({"create", "--domain-mesh", model.string(), "--vertex-radii", bad_file.string()});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("bad-radii.txt:3: \"zero\" is not a number"));
  const RunResult both = Run({"create", "--domain-mesh", model.string(), "--vertex-radii",
                              radii.string(), "--radius", "0.01"});
  EXPECT_EQ(both.exit_code, 2);
  EXPECT_THAT(both.err, HasSubstr("give exactly one of"));
  // The server: a sizing steeper than 1-Lipschitz, with the triangle.
  std::ostringstream steep;
  for (int64_t i = 0; i < vertices; ++i) steep << (i % 2 == 0 ? 10.0 : 0.01) << "\n";
  const fs::path steep_file = Dir() / "steep-radii.txt";
  WriteText(steep_file, steep.str());
  const RunResult refused =
      Run({"create", "--domain-mesh", model.string(), "--vertex-radii", steep_file.string()});
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_THAT(refused.err,
              HasSubstr("INVALID_ARGUMENT: session.sizing.per_vertex.radii: triangle"));
  EXPECT_THAT(refused.err, HasSubstr("1-Lipschitz"));
}

// Table 3 on a surface through the real server and CLI: the elephant tuned non-obtuse (a budget
// of 300 attempts keeps it short), its mesh compared with the created centres; the server
// stopped and started again on the same data folder gives the same comparison (the initial
// centres are read back from the store).
TEST(SurfaceRestartTest, TheReferenceComparisonSurvivesARestart) {
  TempDir dir;
  const auto run = [&](const Server& server, const std::vector<std::string>& args) {
    return RunClient(dir.path(), server.address(), args);
  };
  std::string before;
  double disks = 0;
  {
    Server server(dir.path());
    ASSERT_GT(server.port(), 0);
    const RunResult create = run(server, {"create", "--domain-mesh", Model("elephant.off").string(),
                                          "--radius", "0.015", "--seed", "5", "--id", "ele"});
    ASSERT_EQ(create.exit_code, 0) << create.err;
    const RunResult stats = run(server, {"--json", "stats", "ele"});
    ASSERT_EQ(stats.exit_code, 0) << stats.err;
    disks = JsonNumber(stats.out, "disk_count");
    const RunResult tune = run(server, {"tune", "ele", "--non-obtuse", "--max-ops", "300"});
    ASSERT_EQ(tune.exit_code, 0) << tune.err;
    const RunResult mesh = run(server, {"--json", "mesh", "ele"});
    ASSERT_EQ(mesh.exit_code, 0) << mesh.err;
    EXPECT_EQ(JsonNumber(mesh.out, "initial_vertex_count"), disks);
    EXPECT_GT(JsonNumber(mesh.out, "hausdorff_percent"), 0);
    EXPECT_GT(JsonNumber(mesh.out, "rms_percent"), 0);
    before = mesh.out.substr(mesh.out.find("\"reference\""));
    before = before.substr(0, before.find('}'));
    EXPECT_EQ(server.Terminate(), 0);
  }
  fs::remove(dir.path() / "port");
  Server again(dir.path());
  ASSERT_GT(again.port(), 0);
  RunResult mesh;
  for (int i = 0; i < 100; ++i) {  // until the restored session is served
    mesh = run(again, {"--json", "mesh", "ele"});
    if (mesh.exit_code == 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_EQ(mesh.exit_code, 0) << mesh.err;
  std::string after = mesh.out.substr(mesh.out.find("\"reference\""));
  after = after.substr(0, after.find('}'));
  EXPECT_EQ(after, before);
  EXPECT_EQ(JsonNumber(after, "initial_vertex_count"), disks);
}

// A sampling truly too coarse for the surface (homer with about 37 disks): GetMesh says so
// instead of returning a broken mesh, on every seed.
TEST_F(DisktuneTest, SurfaceMeshOfATooCoarseSamplingIsRefused) {
  for (const std::string seed : {"1", "5"}) {
    const std::string id = "coarse-homer-" + seed;
    const RunResult create = Run({"create", "--domain-mesh", Model("homer.off").string(),
                                  "--radius", "0.12", "--seed", seed, "--id", id});
    ASSERT_EQ(create.exit_code, 0) << create.err;
    const RunResult mesh = Run({"mesh", id, "--out", (Dir() / (id + ".obj")).string()});
    EXPECT_EQ(mesh.exit_code, 1);
    EXPECT_THAT(mesh.err, HasSubstr("FAILED_PRECONDITION"));
    EXPECT_THAT(mesh.err, HasSubstr("the sampling is too coarse for this surface"));
    EXPECT_EQ(Run({"delete", id}).exit_code, 0);
  }
}

TEST_F(DisktuneTest, BadSurfaceFilesAreRefusedWithThePlace) {
  // Unreadable: the client says file and line (usage error, exit 2).
  const fs::path broken = Dir() / "broken.off";
  WriteText(broken, "OFF\n3 1 0\n0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n");
  const RunResult read = Run({"create", "--domain-mesh", broken.string(), "--radius", "0.1"});
  EXPECT_EQ(read.exit_code, 2);
  EXPECT_THAT(read.err, HasSubstr("broken.off:4: \"zero\" is not a number"));
  // Readable but not a valid surface: the server says where (INVALID_ARGUMENT, exit 1).
  const fs::path fins = Dir() / "fins.obj";
  WriteText(fins, "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 2 1 5\n");
  const RunResult manifold = Run({"create", "--domain-mesh", fins.string(), "--radius", "0.1"});
  EXPECT_EQ(manifold.exit_code, 1);
  EXPECT_THAT(manifold.err, HasSubstr("INVALID_ARGUMENT: session.domain.surface_mesh: the edge "
                                      "(0, 1) is non-manifold"));
  // An open square as ASCII PLY works.
  const fs::path square = Dir() / "square.ply";
  WriteText(square,
            "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
            "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
            "end_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n");
  const RunResult ply =
      Run({"create", "--domain-mesh", square.string(), "--radius", "0.05", "--id", "square"});
  ASSERT_EQ(ply.exit_code, 0) << ply.err;
  EXPECT_EQ(Run({"delete", "square"}).exit_code, 0);
}

// Tuning on a surface (issue 13 item 4) through the CLI: the elephant's mesh ends with fewer
// obtuse triangles (none at this radius), every revision verified, and GetMesh agrees; then a
// density target.
TEST_F(DisktuneTest, SurfaceNonObtuseTuneEndsVerifiedWithFewerObtuseTriangles) {
  const fs::path model = Model("elephant.off");
  ASSERT_TRUE(fs::exists(model)) << model << " is missing: install libcgal-demo "
                                 << "(deploy/install-deps.sh) and rebuild";
  const RunResult create = Run({"create", "--domain-mesh", model.string(), "--radius", "0.011",
                                "--seed", "3", "--id", "elephant-tune"});
  ASSERT_EQ(create.exit_code, 0) << create.err;
  const RunResult before = Run({"--json", "mesh", "elephant-tune"});
  ASSERT_EQ(before.exit_code, 0) << before.err;
  const double obtuse_before = JsonNumber(before.out, "obtuse_count");
  EXPECT_GT(obtuse_before, 500);

  const RunResult tune = Run({"tune", "elephant-tune", "--non-obtuse"});
  ASSERT_EQ(tune.exit_code, 0) << tune.err;
  EXPECT_THAT(tune.out, HasSubstr("relocations"));
  EXPECT_THAT(tune.out, HasSubstr("conflict-free:       yes"));
  EXPECT_THAT(tune.out, HasSubstr("maximal:             yes"));

  const RunResult stats = Run({"--json", "stats", "elephant-tune"});
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  EXPECT_THAT(stats.out, HasSubstr("\"conflict_free\": true"));
  EXPECT_THAT(stats.out, HasSubstr("\"maximal\": true"));
  EXPECT_GT(JsonNumber(stats.out, "revision"), 1);
  const RunResult after = Run({"--json", "mesh", "elephant-tune"});
  ASSERT_EQ(after.exit_code, 0) << after.err;
  const double obtuse_after = JsonNumber(after.out, "obtuse_count");
  EXPECT_LT(obtuse_after, obtuse_before);
  EXPECT_EQ(JsonNumber(after.out, "vertex_count"), JsonNumber(stats.out, "disk_count"));
  if (obtuse_after == 0) {
    EXPECT_THAT(tune.out, HasSubstr("non-obtuse (no mesh angle above 90 degrees)"));
    // A second non-obtuse Tune has nothing to do.
    const RunResult again = Run({"--json", "tune", "elephant-tune", "--non-obtuse"});
    ASSERT_EQ(again.exit_code, 0) << again.err;
    EXPECT_THAT(again.out, HasSubstr("\"stop_reason\": \"STOP_REASON_NON_OBTUSE\""));
  } else {
    EXPECT_THAT(tune.out, HasSubstr("why:"));
  }
  // The density objective on the same surface: void-diameter injection to 0.58.
  const RunResult denser = Run({"tune", "elephant-tune", "--target", "0.58"});
  ASSERT_EQ(denser.exit_code, 0) << denser.err;
  const RunResult denser_stats = Run({"--json", "stats", "elephant-tune"});
  ASSERT_EQ(denser_stats.exit_code, 0) << denser_stats.err;
  EXPECT_THAT(denser_stats.out, HasSubstr("\"maximal\": true"));
  EXPECT_NEAR(JsonNumber(denser_stats.out, "density"), 0.58, 0.005);
  EXPECT_EQ(Run({"delete", "elephant-tune"}).exit_code, 0);
}

}  // namespace
}  // namespace disktune::integration

// The fibre RVE exports: the geometry's areas are exact, and gmsh meshes an exported RVE of 500
// fibres at Vf 0.67 into fibre and matrix element sets of the right areas, every fibre one
// separate piece (its parts across the border joined by the periodic pairs), and every border
// node paired with the node opposite.
#include "client/fibre_export.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <numbers>
#include <numeric>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "client/fibre_rve.h"
#include "client/gmsh_mesh.h"
#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"
#include "server/engine/tuning/density_tuner.h"
#include "server/engine/tuning/fibre_parameters.h"

namespace disktune {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(FibreRveTest, PiecesAddUpToTheFibresAndTheSquare) {
  const double r = 0.1;
  // Inside, across the left border, across the bottom, and either over the corner or near it
  // (two cuts without the corner: a sliver of matrix at the corner).
  for (const std::vector<double>& corner : {std::vector<double>{0.02, 0.03}, {0.08, 0.09}}) {
    std::vector<double> xy = {0.5, 0.5, 0.03, 0.4, 0.7, 0.95};
    xy.insert(xy.end(), corner.begin(), corner.end());
    const auto rve = BuildFibreRve(xy, 1.0, r);
    ASSERT_TRUE(rve.ok()) << rve.status();
    EXPECT_NEAR(rve->fibre_area, 4 * kPi * r * r, 1e-12);
    EXPECT_NEAR(rve->fibre_area + rve->matrix_area, 1.0, 1e-12);
    EXPECT_GT(rve->border_margin, 0.01);
    EXPECT_NE(rve->geo.find("Periodic Curve"), std::string::npos);
    EXPECT_NE(rve->geo.find("Physical Surface(\"FIBRE_4\""), std::string::npos);
  }
}

TEST(FibreRveTest, RefusesOverlapsAndStrayCentres) {
  EXPECT_EQ(BuildFibreRve({0.5, 0.5, 0.55, 0.5}, 1.0, 0.05).status().code(),
            absl::StatusCode::kInvalidArgument);
  // Overlapping across the border.
  EXPECT_EQ(BuildFibreRve({0.01, 0.5, 0.97, 0.5}, 1.0, 0.05).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(BuildFibreRve({1.2, 0.5}, 1.0, 0.05).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(BuildFibreRve({0.5, 0.5}, 1.0, 0.3).status().code(),
            absl::StatusCode::kInvalidArgument);
}

// What the test reads back from the .inp.
struct Inp {
  std::map<uint64_t, std::pair<double, double>> nodes;
  std::map<std::string, std::vector<uint64_t>> elsets;  // MATRIX, FIBRES, FIBRE_k
  std::map<uint64_t, std::array<uint64_t, 3>> elements;
  std::map<std::string, std::vector<uint64_t>> nsets;
};

Inp ReadInp(const std::string& path) {
  std::ifstream in(path);
  Inp inp;
  std::string line, mode, set;
  while (std::getline(in, line)) {
    if (line.rfind("**", 0) == 0) continue;
    if (line.rfind("*", 0) == 0) {
      const auto param = [&](const std::string& key) {
        const size_t at = line.find(key + "=");
        if (at == std::string::npos) return std::string();
        const size_t end = line.find(',', at);
        return line.substr(at + key.size() + 1,
                           end == std::string::npos ? end : end - at - key.size() - 1);
      };
      if (line.rfind("*Node", 0) == 0)
        mode = "node";
      else if (line.rfind("*Element", 0) == 0)
        mode = "element", set = param("elset");
      else if (line.rfind("*Elset", 0) == 0)
        mode = "elset", set = param("elset");
      else if (line.rfind("*Nset", 0) == 0)
        mode = "nset", set = param("nset");
      else
        mode = "";
      continue;
    }
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream values(line);
    if (mode == "node") {
      uint64_t tag;
      double x, y;
      values >> tag >> x >> y;
      inp.nodes[tag] = {x, y};
    } else if (mode == "element") {
      uint64_t id;
      std::array<uint64_t, 3> n;
      values >> id >> n[0] >> n[1] >> n[2];
      inp.elements[id] = n;
      inp.elsets[set].push_back(id);
    } else if (mode == "elset" || mode == "nset") {
      for (uint64_t v; values >> v;) (mode == "elset" ? inp.elsets : inp.nsets)[set].push_back(v);
    }
  }
  return inp;
}

bool GmshInstalled() { return std::system("gmsh -version > /dev/null 2>&1") == 0; }

TEST(FibreExportTest, FiveHundredFibresAtVf067MeshPeriodically) {
  if (!GmshInstalled()) GTEST_SKIP() << "the gmsh command is not installed";
  // R for 500 fibres at Vf 0.67 on the unit torus, a gap of 0.05 R.
  const double r = std::sqrt(0.67 / (500 * kPi));
  const FibreParameters fibres{r, 0.05 * r};
  const Domain torus = *Domain::PeriodicSquare(1.0);
  Packing packing = *SampleMaximalPoissonDisks(
      torus, *SizingFunction::Uniform(fibres.sampling_radius())->BindTo(torus), 14);
  TuningOptions options;
  options.target_density = DensityForVolumeFraction(fibres, 0.67);
  options.seed = 14;
  auto tuner = DensityTuner::Create(packing, options);
  ASSERT_TRUE(tuner.ok()) << tuner.status();
  ASSERT_EQ(tuner->RunToStop(packing, RunControl()).stop, TuningStop::kTargetReached);
  ASSERT_NEAR(static_cast<double>(packing.size()), 500, 1.0);
  std::vector<double> xy;
  for (const Point2 c : packing.centers()) xy.insert(xy.end(), {c.x, c.y});

  char dir_template[] = "/tmp/fibre_export_testXXXXXX";
  ASSERT_NE(mkdtemp(dir_template), nullptr);
  const std::string dir = dir_template;
  const auto exported = ExportFibreRve(xy, 1.0, r, fibres.min_gap, dir + "/rve.inp");
  ASSERT_TRUE(exported.ok()) << exported.status();
  ASSERT_EQ(exported->files.size(), 3u);  // .geo, .msh, .inp
  const double vf = static_cast<double>(packing.size()) * kPi * r * r;
  EXPECT_NEAR(exported->rve.fibre_area, vf, 1e-12);

  const Inp inp = ReadInp(dir + "/rve.inp");
  const auto area = [&](uint64_t element) {
    const auto& n = inp.elements.at(element);
    const auto [ax, ay] = inp.nodes.at(n[0]);
    const auto [bx, by] = inp.nodes.at(n[1]);
    const auto [cx, cy] = inp.nodes.at(n[2]);
    return 0.5 * ((bx - ax) * (cy - ay) - (by - ay) * (cx - ax));
  };
  double fibre_area = 0, matrix_area = 0;
  for (const uint64_t e : inp.elsets.at("FIBRES")) {
    EXPECT_GT(area(e), 0) << "element " << e << " is not counter-clockwise";
    fibre_area += area(e);
  }
  for (const uint64_t e : inp.elsets.at("MATRIX")) {
    EXPECT_GT(area(e), 0) << "element " << e << " is not counter-clockwise";
    matrix_area += area(e);
  }
  EXPECT_NEAR(fibre_area + matrix_area, 1.0, 1e-9);
  EXPECT_NEAR(fibre_area / vf, 1.0, 0.005) << "fibre area " << fibre_area << ", Vf " << vf;
  EXPECT_NEAR(matrix_area / (1 - vf), 1.0, 0.005) << "matrix area " << matrix_area;

  // The periodic pairs: ordered node sets, each pair a translate by the side.
  const auto expect_pairs = [&](const char* a, const char* b, double dx, double dy) {
    const std::vector<uint64_t>& from = inp.nsets.at(a);
    const std::vector<uint64_t>& to = inp.nsets.at(b);
    ASSERT_EQ(from.size(), to.size()) << a << " " << b;
    EXPECT_GT(from.size(), 100u);
    for (size_t k = 0; k < from.size(); ++k) {
      const auto [x0, y0] = inp.nodes.at(from[k]);
      const auto [x1, y1] = inp.nodes.at(to[k]);
      EXPECT_NEAR(x1 - x0, dx, 1e-9) << a << " pair " << k;
      EXPECT_NEAR(y1 - y0, dy, 1e-9) << a << " pair " << k;
    }
  };
  expect_pairs("PBC_LEFT", "PBC_RIGHT", 1.0, 0.0);
  expect_pairs("PBC_BOTTOM", "PBC_TOP", 0.0, 1.0);
  // Every border node is paired (or a corner).
  size_t border = 0;
  for (const auto& [tag, xy_node] : inp.nodes) {
    const auto [x, y] = xy_node;
    if (std::abs(x) < 1e-9 || std::abs(x - 1) < 1e-9 || std::abs(y) < 1e-9 ||
        std::abs(y - 1) < 1e-9) {
      ++border;
    }
  }
  EXPECT_EQ(border,
            2 * inp.nsets.at("PBC_LEFT").size() + 2 * inp.nsets.at("PBC_BOTTOM").size() + 4);

  // Every fibre separate: its own nodes, and one piece once the periodic pairs are joined.
  std::map<uint64_t, uint64_t> parent;
  const std::function<uint64_t(uint64_t)> find = [&](uint64_t v) -> uint64_t {
    auto it = parent.find(v);
    if (it == parent.end() || it->second == v) return v;
    return it->second = find(it->second);
  };
  const auto join = [&](uint64_t a, uint64_t b) { parent[find(a)] = find(b); };
  for (const auto& [a, b] :
       {std::pair{"PBC_LEFT", "PBC_RIGHT"}, std::pair{"PBC_BOTTOM", "PBC_TOP"}}) {
    for (size_t k = 0; k < inp.nsets.at(a).size(); ++k)
      join(inp.nsets.at(a)[k], inp.nsets.at(b)[k]);
  }
  std::map<uint64_t, int> owner;  // node -> fibre
  int fibre_sets = 0;
  for (int k = 1; k <= static_cast<int>(packing.size()); ++k) {
    const auto it = inp.elsets.find("FIBRE_" + std::to_string(k));
    ASSERT_NE(it, inp.elsets.end()) << "no set FIBRE_" << k;
    ASSERT_FALSE(it->second.empty()) << "FIBRE_" << k << " is empty";
    ++fibre_sets;
    std::map<uint64_t, uint64_t> local;  // union-find over this fibre's elements' nodes
    const std::function<uint64_t(uint64_t)> root = [&](uint64_t v) -> uint64_t {
      auto f = local.find(v);
      if (f == local.end() || f->second == v) return v;
      return f->second = root(f->second);
    };
    for (const uint64_t e : it->second) {
      const auto& n = inp.elements.at(e);
      for (const uint64_t v : n) {
        const auto [o, inserted] = owner.emplace(v, k);
        EXPECT_EQ(o->second, k) << "node " << v << " is in fibres " << o->second << " and " << k;
      }
      const uint64_t a = root(find(n[0]));
      for (int q = 1; q < 3; ++q) local[root(find(n[q]))] = a;
      local.emplace(a, a);
    }
    std::set<uint64_t> roots;
    for (const uint64_t e : it->second) roots.insert(root(find(inp.elements.at(e)[0])));
    EXPECT_EQ(roots.size(), 1u) << "FIBRE_" << k << " is in " << roots.size() << " pieces";
  }
  EXPECT_EQ(fibre_sets, packing.size());
  EXPECT_EQ(inp.elsets.at("FIBRES").size() + inp.elsets.at("MATRIX").size(), inp.elements.size());

  // The .msh: Gmsh's own periodic links are translates by the side too.
  std::ifstream msh_file(dir + "/rve.msh");
  std::stringstream text;
  text << msh_file.rdbuf();
  const auto msh = ReadGmshMsh41(text.str());
  ASSERT_TRUE(msh.ok()) << msh.status();
  EXPECT_EQ(msh->nodes.size(), inp.nodes.size());
  ASSERT_FALSE(msh->periodic_nodes.empty());
  for (const auto& [node, master] : msh->periodic_nodes) {
    const auto [x1, y1] = inp.nodes.at(node);
    const auto [x0, y0] = inp.nodes.at(master);
    const double dx = x1 - x0, dy = y1 - y0;
    EXPECT_TRUE((std::abs(dx - 1) < 1e-9 && std::abs(dy) < 1e-9) ||
                (std::abs(dx) < 1e-9 && std::abs(dy - 1) < 1e-9))
        << node << " -> " << master << ": " << dx << ", " << dy;
  }
  for (const std::string& f : exported->files) std::remove(f.c_str());
  std::remove((dir + "/rve.gmsh.log").c_str());
  rmdir(dir.c_str());
}

TEST(FibreExportTest, MeshesNeedAGapAndCsvHasTheFibreRadius) {
  char dir_template[] = "/tmp/fibre_export_testXXXXXX";
  ASSERT_NE(mkdtemp(dir_template), nullptr);
  const std::string dir = dir_template;
  EXPECT_EQ(ExportFibreRve({0.5, 0.5}, 1.0, 0.1, 0.0, dir + "/a.inp").status().code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(ExportFibreRve({0.5, 0.5}, 1.0, 0.1, 0.0, dir + "/a.txt").status().code(),
            absl::StatusCode::kInvalidArgument);
  ASSERT_TRUE(ExportFibreRve({0.5, 0.25}, 1.0, 0.1, 0.0, dir + "/a.csv").ok());
  std::ifstream csv(dir + "/a.csv");
  std::string header, row;
  std::getline(csv, header);
  std::getline(csv, row);
  EXPECT_EQ(header, "x,y,fibre_radius");
  EXPECT_EQ(row, "0.5,0.25,0.10000000000000001");
  std::remove((dir + "/a.csv").c_str());
  rmdir(dir.c_str());
}

}  // namespace
}  // namespace disktune

#include "client/sizing_spec.h"

#include <sstream>
#include <vector>

#include "client/args.h"
#include "client/connection.h"

namespace disktune::cli {
namespace {

namespace v1 = disktune::v1;

// "minx miny maxx maxy nx ny" then nx * ny radii, row-major (j then i), whitespace-separated.
v1::GridSizing ReadGridFile(const std::string& path) {
  std::stringstream in(ReadFile(path));
  v1::GridSizing grid;
  double min_x, min_y, max_x, max_y;
  long long nx, ny;
  if (!(in >> min_x >> min_y >> max_x >> max_y >> nx >> ny) || nx < 1 || ny < 1 ||
      nx * ny > (1LL << 24)) {
    throw UsageError{"the grid file \"" + path +
                     "\" must start with \"minx miny maxx maxy nx ny\" (nx, ny >= 1)"};
  }
  grid.set_min_x(min_x);
  grid.set_min_y(min_y);
  grid.set_max_x(max_x);
  grid.set_max_y(max_y);
  grid.set_nx(static_cast<int>(nx));
  grid.set_ny(static_cast<int>(ny));
  for (long long k = 0; k < nx * ny; ++k) {
    double value;
    if (!(in >> value)) {
      throw UsageError{"the grid file \"" + path +
                       "\" must hold nx * ny = " + std::to_string(nx * ny) +
                       " values after its first line, got " + std::to_string(k)};
    }
    grid.add_values(value);
  }
  return grid;
}

}  // namespace

v1::Sizing ParseSizing(const std::string& spec) {
  v1::Sizing sizing;
  const size_t colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  const std::string args = colon == std::string::npos ? "" : spec.substr(colon + 1);
  if (kind == "linear") {
    const std::vector<double> v = ParseDoubleList(args, "--sizing linear");
    if (v.size() != 7) throw UsageError{"--sizing linear:ox,oy,r0,gx,gy,rmin,rmax needs 7 numbers"};
    v1::LinearSizing* l = sizing.mutable_linear();
    l->set_origin_x(v[0]);
    l->set_origin_y(v[1]);
    l->set_r0(v[2]);
    l->set_gradient_x(v[3]);
    l->set_gradient_y(v[4]);
    l->set_r_min(v[5]);
    l->set_r_max(v[6]);
  } else if (kind == "radial") {
    const std::vector<double> v = ParseDoubleList(args, "--sizing radial");
    if (v.size() != 6) throw UsageError{"--sizing radial:cx,cy,rc,slope,rmin,rmax needs 6 numbers"};
    v1::RadialSizing* r = sizing.mutable_radial();
    r->set_center_x(v[0]);
    r->set_center_y(v[1]);
    r->set_r_center(v[2]);
    r->set_slope(v[3]);
    r->set_r_min(v[4]);
    r->set_r_max(v[5]);
  } else if (kind == "grid") {
    *sizing.mutable_grid() = ReadGridFile(args);
  } else {
    throw UsageError{"--sizing must be linear:..., radial:... or grid:FILE, got \"" + spec + "\""};
  }
  return sizing;
}

}  // namespace disktune::cli

// The --sizing syntax of `disktune create`: its help text (shown by `disktune --help` and
// `disktune create --help`) and its reading into the API's Sizing.
#ifndef DISKTUNE_CLIENT_SIZING_SPEC_H_
#define DISKTUNE_CLIENT_SIZING_SPEC_H_

#include <string>

#include "disktune/v1/packing_service.pb.h"

namespace disktune::cli {

inline constexpr char kSizingHelp[] =
    "  --radius R          uniform: every disk has radius R > 0\n"
    "  --sizing linear:ox,oy,r0,gx,gy,rmin,rmax\n"
    "                      r(x) = clamp(r0 + (gx, gy) . (x - (ox, oy)), rmin, rmax);\n"
    "                      |(gx, gy)| <= 1 (r must be 1-Lipschitz), 0 < rmin <= rmax\n"
    "  --sizing radial:cx,cy,rc,slope,rmin,rmax\n"
    "                      r(x) = clamp(rc + slope * |x - (cx, cy)|, rmin, rmax); |slope| <= 1\n"
    "                      (on the torus |x - c| is the periodic distance)\n"
    "  --sizing grid:FILE  bilinear radii on a regular grid; FILE holds\n"
    "                      \"minx miny maxx maxy nx ny\" then nx*ny radii, row-major (all i for\n"
    "                      j = 0, then j = 1, ...), whitespace-separated; on the torus the grid\n"
    "                      is periodic and the extent is ignored\n"
    "  --vertex-radii FILE surface domains (--domain-mesh): one radius per mesh vertex, in its\n"
    "                      order, whitespace-separated (# starts a comment), interpolated over\n"
    "                      each triangle; every triangle's gradient at most 1 (1-Lipschitz)\n"
    "  Lengths are in the domain's units; a packing of area A holds about 0.7 A / r^2 disks.\n";

// linear:..., radial:... or grid:FILE; UsageError for anything else or a wrong count of numbers.
// The server judges the values.
disktune::v1::Sizing ParseSizing(const std::string& spec);

}  // namespace disktune::cli

#endif  // DISKTUNE_CLIENT_SIZING_SPEC_H_

// A packing of a surface domain: centres on the triangle mesh S with one radius, or with a
// radius each for variable sizing (guide section 10). A plain value: the surface sampler makes
// it, the surface verifier checks it.
#ifndef DISKTUNE_SERVER_ENGINE_PACKING_SURFACE_PACKING_H_
#define DISKTUNE_SERVER_ENGINE_PACKING_SURFACE_PACKING_H_

#include <algorithm>
#include <cstdint>
#include <vector>

#include "server/engine/geometry/geometry3.h"

namespace disktune {

struct SurfacePacking {
  // The uniform radius; with variable sizing (radii filled) the smallest of the radii.
  double radius = 0;
  std::vector<Point3> centres;
  // The input triangle each centre lies on (index into SurfaceMesh::triangles()).
  std::vector<int32_t> triangles;
  // Variable sizing (issue 13, per-vertex radii): empty means every disk has `radius`; when
  // filled, one radius per centre, r_i = r(p_i) of the sizing at the centre, and `radius` holds
  // the smallest of them.
  std::vector<double> radii;

  bool variable() const { return !radii.empty(); }
  double radius_of(size_t i) const { return radii.empty() ? radius : radii[i]; }
  // The largest radius (`radius` when uniform).
  double max_radius() const {
    return radii.empty() ? radius : *std::max_element(radii.begin(), radii.end());
  }
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_PACKING_SURFACE_PACKING_H_

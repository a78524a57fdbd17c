// A packing of a surface domain: centres on the triangle mesh S with one radius (guide section
// 10). A plain value: the surface sampler makes it, the surface verifier checks it.
#ifndef DISKTUNE_SERVER_ENGINE_PACKING_SURFACE_PACKING_H_
#define DISKTUNE_SERVER_ENGINE_PACKING_SURFACE_PACKING_H_

#include <cstdint>
#include <vector>

#include "server/engine/geometry/geometry3.h"

namespace disktune {

struct SurfacePacking {
  double radius = 0;
  std::vector<Point3> centres;
  // The input triangle each centre lies on (index into SurfaceMesh::triangles()).
  std::vector<int32_t> triangles;
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_PACKING_SURFACE_PACKING_H_

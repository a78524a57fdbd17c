// A variable sizing function on a surface domain (issue 13 item 1): one radius per vertex of the
// triangle mesh S, interpolated linearly (barycentric) over each triangle. Linear interpolation
// has a constant gradient on a triangle, so the sizing is 1-Lipschitz along S (guide section 2)
// iff every triangle's gradient is at most 1 long; Create refuses a steeper one.
#ifndef DISKTUNE_SERVER_ENGINE_DOMAIN_SURFACE_SIZING_H_
#define DISKTUNE_SERVER_ENGINE_DOMAIN_SURFACE_SIZING_H_

#include <cstdint>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "server/engine/domain/surface_mesh.h"
#include "server/engine/geometry/geometry3.h"

namespace disktune {

class SurfaceSizing {
 public:
  // Validates per-vertex radii on `mesh`. INVALID_ARGUMENT, saying which vertex or triangle,
  // when: their count differs from the mesh's vertex count; a radius is not finite or outside
  // [kMinLength, kMaxLength] (the uniform radius's bounds); a triangle's gradient is longer than
  // 1 + kEps (steeper than 1-Lipschitz along S). Vertices no triangle uses are checked too.
  static absl::StatusOr<SurfaceSizing> Create(const SurfaceMesh& mesh, std::vector<double> radii);

  // The radius at x on triangle t: the barycentric interpolation of its vertices' radii, x
  // projected on the triangle's plane (coordinates clamped to the triangle, so the result stays
  // within its corner radii even for a point a rounding error outside).
  double RadiusAt(int64_t t, Point3 x) const;
  // The smallest and largest radius at the vertices triangles use (the extremes over S).
  double min_radius() const { return min_; }
  double max_radius() const { return max_; }
  // The radius of each mesh vertex, as given.
  const std::vector<double>& radii() const { return radii_; }
  const SurfaceMesh& mesh() const { return mesh_; }

 private:
  SurfaceSizing(SurfaceMesh mesh, std::vector<double> radii, double min, double max)
      : mesh_(std::move(mesh)), radii_(std::move(radii)), min_(min), max_(max) {}
  SurfaceMesh mesh_;  // shares its data with the caller's copy
  std::vector<double> radii_;
  double min_ = 0;
  double max_ = 0;
};

// The length of the gradient of the linear function with values f0, f1, f2 at a, b, c on their
// triangle's plane.
double LinearGradientLength(const Triangle3& t, double f0, double f1, double f2);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_DOMAIN_SURFACE_SIZING_H_

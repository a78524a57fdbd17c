#include "server/engine/domain/surface_sizing.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "server/engine/geometry/geometry.h"
#include "server/engine/geometry/tolerance.h"

namespace disktune {

double LinearGradientLength(const Triangle3& t, double f0, double f1, double f2) {
  // The gradient g in the plane with g . e1 = f1 - f0 and g . e2 = f2 - f0: with the Gram matrix
  // G of (e1, e2), |g|^2 = d^T G^-1 d.
  const Vector3 e1 = t.b - t.a, e2 = t.c - t.a;
  const double d00 = Dot(e1, e1), d01 = Dot(e1, e2), d11 = Dot(e2, e2);
  const double det = d00 * d11 - d01 * d01;
  const double g1 = f1 - f0, g2 = f2 - f0;
  const double squared = (d11 * g1 * g1 - 2 * d01 * g1 * g2 + d00 * g2 * g2) / det;
  return std::sqrt(std::max(squared, 0.0));
}

absl::StatusOr<SurfaceSizing> SurfaceSizing::Create(const SurfaceMesh& mesh,
                                                    std::vector<double> radii) {
  if (radii.size() != mesh.vertices().size()) {
    return absl::InvalidArgumentError(absl::StrCat("the sizing has ", radii.size(),
                                                   " radii; give one per mesh vertex (",
                                                   mesh.vertices().size(), ")"));
  }
  for (size_t i = 0; i < radii.size(); ++i) {
    const double r = radii[i];
    if (!std::isfinite(r) || r < kMinLength || r > kMaxLength) {
      return absl::InvalidArgumentError(absl::StrCat("the radius of vertex ", i, " is ", r,
                                                     "; radii must be finite and in [", kMinLength,
                                                     ", ", kMaxLength, "]"));
    }
  }
  double lo = radii[static_cast<size_t>(mesh.triangles()[0][0])], hi = lo;
  for (int64_t t = 0; t < mesh.triangle_count(); ++t) {
    const MeshTriangle& v = mesh.triangles()[static_cast<size_t>(t)];
    const double f0 = radii[static_cast<size_t>(v[0])], f1 = radii[static_cast<size_t>(v[1])],
                 f2 = radii[static_cast<size_t>(v[2])];
    lo = std::min({lo, f0, f1, f2});
    hi = std::max({hi, f0, f1, f2});
    const double gradient = LinearGradientLength(mesh.triangle(t), f0, f1, f2);
    if (!(gradient <= 1 + kEps)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "triangle ", t, " (", v[0], ", ", v[1], ", ", v[2], "): the sizing's gradient there is ",
          gradient, " long (radii ", f0, ", ", f1, ", ", f2,
          "); a sizing must be 1-Lipschitz along the surface (gradient at most 1)"));
    }
  }
  return SurfaceSizing(mesh, std::move(radii), lo, hi);
}

double SurfaceSizing::RadiusAt(int64_t t, Point3 x) const {
  const MeshTriangle& v = mesh_.triangles()[static_cast<size_t>(t)];
  const double f0 = radii_[static_cast<size_t>(v[0])], f1 = radii_[static_cast<size_t>(v[1])],
               f2 = radii_[static_cast<size_t>(v[2])];
  const Triangle3 tri = mesh_.triangle(t);
  const Vector3 e1 = tri.b - tri.a, e2 = tri.c - tri.a, w = x - tri.a;
  const double d00 = Dot(e1, e1), d01 = Dot(e1, e2), d11 = Dot(e2, e2);
  const double d20 = Dot(w, e1), d21 = Dot(w, e2);
  const double det = d00 * d11 - d01 * d01;
  const double b1 = (d11 * d20 - d01 * d21) / det;
  const double b2 = (d00 * d21 - d01 * d20) / det;
  const double r = f0 + b1 * (f1 - f0) + b2 * (f2 - f0);
  return std::clamp(r, std::min({f0, f1, f2}), std::max({f0, f1, f2}));
}

}  // namespace disktune

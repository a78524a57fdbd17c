// The sizing function r(x) > 0: the radius of a disk centred at x.
#ifndef DISKTUNE_SERVER_ENGINE_DOMAIN_SIZING_FUNCTION_H_
#define DISKTUNE_SERVER_ENGINE_DOMAIN_SIZING_FUNCTION_H_

#include <cstddef>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "server/engine/domain/domain.h"
#include "server/engine/geometry/geometry.h"

namespace disktune {

class SizingFunction {
 public:
  enum class Kind { kUniform, kLinear, kRadial, kGrid };

  // r(x) = radius.
  static absl::StatusOr<SizingFunction> Uniform(double radius);
  // r(x) = clamp(r0 + gradient . (x - origin), r_min, r_max); |gradient| <= 1.
  static absl::StatusOr<SizingFunction> Linear(Point2 origin, double r0, Vector2 gradient,
                                               double r_min, double r_max);
  // r(x) = clamp(r_center + slope |x - center|, r_min, r_max); |slope| <= 1. On the torus
  // |x - center| is the periodic distance.
  static absl::StatusOr<SizingFunction> Radial(Point2 center, double r_center, double slope,
                                               double r_min, double r_max);
  // Bilinear interpolation of nx * ny node values on a regular grid spanning `extent`
  // (node (i, j) at extent.lo + (i hx, j hy), values row-major in j then i), clamped to the
  // extent outside it. On the torus the grid is periodic: nx * ny nodes spaced side/nx, side/ny.
  static absl::StatusOr<SizingFunction> Grid(Box2 extent, int nx, int ny,
                                             std::vector<double> values);

  // Binds the function to a domain: checks r > 0 over D, 1-Lipschitz, periodic consistency on the
  // torus, and computes min_radius()/max_radius() over D. Every radius query needs a bound
  // function.
  absl::StatusOr<SizingFunction> BindTo(const Domain& domain) const;

  Kind kind() const { return kind_; }
  bool uniform() const { return kind_ == Kind::kUniform; }
  double Radius(Point2 p) const;
  // Bounds of r over the bound domain (exact for uniform, conservative otherwise).
  double min_radius() const { return r_min_; }
  double max_radius() const { return r_max_; }
  // The integral of 1 / r(x)^2 over D, estimated on a grid: N ~ c * this for a packing.
  double InverseSquareIntegral(const Domain& domain) const;
  std::string ToString() const;
  // Bytes this function holds beyond its own size (a grid's node values).
  size_t MemoryBytes() const { return values_.capacity() * sizeof(double); }

 private:
  SizingFunction() = default;
  // A linear or radial function with its clamp [r_min, r_max] set (checked by the caller).
  static SizingFunction Clamped(Kind kind, Point2 origin, double r0, double r_min, double r_max);
  Kind kind_ = Kind::kUniform;
  // Parameters, by kind.
  double radius_ = 0;    // uniform
  Point2 origin_;        // linear origin / radial center
  Vector2 gradient_;     // linear
  double r0_ = 0;        // linear r0 / radial r_center
  double slope_ = 0;     // radial
  double clamp_lo_ = 0;  // linear and radial clamps
  double clamp_hi_ = 0;
  Box2 extent_;  // grid
  int nx_ = 0, ny_ = 0;
  std::vector<double> values_;  // grid
  double period_ = 0;           // > 0 once bound to a torus
  double r_min_ = 0, r_max_ = 0;
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_DOMAIN_SIZING_FUNCTION_H_

#include "server/engine/sizing_function.h"

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace disktune {

absl::StatusOr<SizingFunction> SizingFunction::Uniform(double radius) {
  if (!std::isfinite(radius) || radius <= 0) {
    return absl::InvalidArgumentError(absl::StrCat("radius ", radius, " must be finite and > 0"));
  }
  SizingFunction f;
  f.kind_ = Kind::kUniform;
  f.radius_ = radius;
  f.r_min_ = f.r_max_ = radius;
  return f;
}

absl::StatusOr<SizingFunction> SizingFunction::Linear(Point2, double, Vector2, double, double) {
  return absl::UnimplementedError("linear sizing: not implemented yet");
}

absl::StatusOr<SizingFunction> SizingFunction::Radial(Point2, double, double, double, double) {
  return absl::UnimplementedError("radial sizing: not implemented yet");
}

absl::StatusOr<SizingFunction> SizingFunction::Grid(Box2, int, int, std::vector<double>) {
  return absl::UnimplementedError("grid sizing: not implemented yet");
}

absl::StatusOr<SizingFunction> SizingFunction::BindTo(const Domain& domain) const {
  SizingFunction f = *this;
  if (domain.periodic()) {
    f.period_ = domain.side();
    if (kind_ == Kind::kUniform && radius_ > 0.25 * domain.side()) {
      return absl::InvalidArgumentError(
          absl::StrCat("radius ", radius_, " exceeds 0.25 * torus side ", 0.25 * domain.side(),
                       ": a disk must not wrap onto itself"));
    }
  }
  if (kind_ != Kind::kUniform) return absl::UnimplementedError("BindTo: not implemented yet");
  return f;
}

double SizingFunction::Radius(Point2) const { return radius_; }

double SizingFunction::InverseSquareIntegral(const Domain& domain) const {
  return domain.area() / (radius_ * radius_);
}

std::string SizingFunction::ToString() const { return absl::StrCat("uniform r = ", radius_); }

}  // namespace disktune

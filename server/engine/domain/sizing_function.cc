#include "server/engine/domain/sizing_function.h"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "server/engine/base/status_macros.h"

namespace disktune {
namespace {

constexpr size_t kMaxGridNodes = 4'000'000;
// Slack for round-off in the Lipschitz checks of user-given numbers.
constexpr double kLipschitzSlack = kRoundOff;
// Midpoint-rule resolution of InverseSquareIntegral.
constexpr int kIntegralCells = 256;

absl::Status CheckFinite(double v, const char* name) {
  if (!std::isfinite(v)) {
    return absl::InvalidArgumentError(
        absl::StrCat("sizing ", name, " is ", v, "; it must be finite"));
  }
  return absl::OkStatus();
}

// The first of `values` that is not finite, by its name.
absl::Status CheckFinite(std::initializer_list<std::pair<double, const char*>> values) {
  for (const auto& [v, name] : values) RETURN_IF_ERROR(CheckFinite(v, name));
  return absl::OkStatus();
}

absl::Status CheckClamp(double r_min, double r_max) {
  RETURN_IF_ERROR(CheckFinite({{r_min, "r_min"}, {r_max, "r_max"}}));
  if (r_min <= 0) {
    return absl::InvalidArgumentError(absl::StrCat("sizing r_min ", r_min, " must be > 0"));
  }
  if (r_min > r_max) {
    return absl::InvalidArgumentError(
        absl::StrCat("sizing r_min ", r_min, " exceeds r_max ", r_max));
  }
  return absl::OkStatus();
}

absl::Status LipschitzError(const char* what, double magnitude) {
  return absl::InvalidArgumentError(
      absl::StrCat("sizing ", what, " ", magnitude,
                   " exceeds 1: r must be 1-Lipschitz (|r(x) - r(y)| <= |x - y|)"));
}

// The steepest bilinear gradient bound over the grid's cells: per cell,
// sqrt((max |dx| / hx)^2 + (max |dy| / hy)^2) over its two x- and two y-differences.
// `wrap` adds the cells that join the last node row / column to the first (torus).
double MaxGridGradient(const std::vector<double>& v, int nx, int ny, double hx, double hy,
                       bool wrap) {
  const int cx = wrap ? nx : nx - 1;
  const int cy = wrap ? ny : ny - 1;
  double worst = 0;
  for (int j = 0; j < cy; ++j) {
    const int j1 = (j + 1) % ny;
    for (int i = 0; i < cx; ++i) {
      const int i1 = (i + 1) % nx;
      const double v00 = v[j * nx + i], v10 = v[j * nx + i1];
      const double v01 = v[j1 * nx + i], v11 = v[j1 * nx + i1];
      const double dx = std::max(std::abs(v10 - v00), std::abs(v11 - v01)) / hx;
      const double dy = std::max(std::abs(v01 - v00), std::abs(v11 - v10)) / hy;
      worst = std::max(worst, std::sqrt(dx * dx + dy * dy));
    }
  }
  return worst;
}

// Shortest distance from c to the closed polygon set (0 inside).
double DistanceToDomain(const Domain& domain, Point2 c) {
  if (domain.Contains(c)) return 0;
  double best = std::numeric_limits<double>::infinity();
  for (const Segment2& s : domain.boundary()) {
    const Vector2 ab = s.b - s.a;
    const double len2 = SquaredLength(ab);
    const double t = len2 > 0 ? std::clamp(Dot(c - s.a, ab) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, Distance(c, s.a + t * ab));
  }
  return best;
}

}  // namespace

absl::StatusOr<SizingFunction> SizingFunction::Uniform(double radius) {
  if (!std::isfinite(radius) || radius <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("sizing radius ", radius, " must be finite and > 0"));
  }
  SizingFunction f;
  f.kind_ = Kind::kUniform;
  f.radius_ = radius;
  f.r_min_ = f.r_max_ = radius;
  return f;
}

SizingFunction SizingFunction::Clamped(Kind kind, Point2 origin, double r0, double r_min,
                                       double r_max) {
  SizingFunction f;
  f.kind_ = kind;
  f.origin_ = origin;
  f.r0_ = r0;
  f.clamp_lo_ = f.r_min_ = r_min;
  f.clamp_hi_ = f.r_max_ = r_max;
  return f;
}

absl::StatusOr<SizingFunction> SizingFunction::Linear(Point2 origin, double r0, Vector2 gradient,
                                                      double r_min, double r_max) {
  RETURN_IF_ERROR(CheckFinite({{origin.x, "origin x"},
                               {origin.y, "origin y"},
                               {r0, "r0"},
                               {gradient.x, "gradient x"},
                               {gradient.y, "gradient y"}}));
  RETURN_IF_ERROR(CheckClamp(r_min, r_max));
  const double g = Length(gradient);
  if (g > 1 + kLipschitzSlack) return LipschitzError("gradient magnitude", g);
  SizingFunction f = Clamped(Kind::kLinear, origin, r0, r_min, r_max);
  f.gradient_ = gradient;
  return f;
}

absl::StatusOr<SizingFunction> SizingFunction::Radial(Point2 center, double r_center, double slope,
                                                      double r_min, double r_max) {
  RETURN_IF_ERROR(CheckFinite(
      {{center.x, "center x"}, {center.y, "center y"}, {r_center, "r_center"}, {slope, "slope"}}));
  RETURN_IF_ERROR(CheckClamp(r_min, r_max));
  if (std::abs(slope) > 1 + kLipschitzSlack) {
    return LipschitzError("slope magnitude", std::abs(slope));
  }
  SizingFunction f = Clamped(Kind::kRadial, center, r_center, r_min, r_max);
  f.slope_ = slope;
  return f;
}

absl::StatusOr<SizingFunction> SizingFunction::Grid(Box2 extent, int nx, int ny,
                                                    std::vector<double> values) {
  for (double c : {extent.lo.x, extent.lo.y, extent.hi.x, extent.hi.y}) {
    RETURN_IF_ERROR(CheckFinite(c, "grid extent coordinate"));
  }
  if (!(extent.width() > 0) || !(extent.height() > 0)) {
    return absl::InvalidArgumentError(absl::StrCat("sizing grid extent is ", extent.width(), " x ",
                                                   extent.height(), "; both sides must be > 0"));
  }
  if (nx < 2 || ny < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("sizing grid has ", nx, " x ", ny, " nodes; it needs at least 2 x 2"));
  }
  const double nodes = static_cast<double>(nx) * ny;
  if (nodes > kMaxGridNodes) {
    return absl::InvalidArgumentError(
        absl::StrCat("sizing grid has ", nodes, " nodes, more than the limit ", kMaxGridNodes));
  }
  if (values.size() != static_cast<size_t>(nodes)) {
    return absl::InvalidArgumentError(
        absl::StrCat("sizing grid has ", values.size(), " values but nx * ny = ", nodes));
  }
  for (size_t k = 0; k < values.size(); ++k) {
    if (!std::isfinite(values[k]) || values[k] <= 0) {
      return absl::InvalidArgumentError(absl::StrCat("sizing grid value ", k, " (i = ", k % nx,
                                                     ", j = ", k / nx, ") is ", values[k],
                                                     "; values must be finite and > 0"));
    }
  }
  const double g = MaxGridGradient(values, nx, ny, extent.width() / (nx - 1),
                                   extent.height() / (ny - 1), /*wrap=*/false);
  if (g > 1 + kLipschitzSlack) return LipschitzError("grid gradient magnitude", g);
  SizingFunction f;
  f.kind_ = Kind::kGrid;
  f.extent_ = extent;
  f.nx_ = nx;
  f.ny_ = ny;
  f.values_ = std::move(values);
  f.r_min_ = *std::min_element(f.values_.begin(), f.values_.end());
  f.r_max_ = *std::max_element(f.values_.begin(), f.values_.end());
  return f;
}

absl::StatusOr<SizingFunction> SizingFunction::BindTo(const Domain& domain) const {
  SizingFunction f = *this;
  f.period_ = domain.periodic() ? domain.side() : 0;
  const Box2& bbox = domain.bounding_box();
  switch (kind_) {
    case Kind::kUniform:
      f.r_min_ = f.r_max_ = radius_;
      break;
    case Kind::kLinear: {
      if (domain.periodic()) {
        if (gradient_.x != 0 || gradient_.y != 0) {
          return absl::InvalidArgumentError(
              "a linear gradient is not periodic; use radial or grid sizing on the periodic "
              "square");
        }
        f.r_min_ = f.r_max_ = std::clamp(r0_, clamp_lo_, clamp_hi_);
        break;
      }
      // A linear function's extremes over a polygon lie at its vertices.
      double lo = std::numeric_limits<double>::infinity();
      double hi = -lo;
      for (const Segment2& s : domain.boundary()) {
        const double r = r0_ + Dot(gradient_, s.a - origin_);
        lo = std::min(lo, r);
        hi = std::max(hi, r);
      }
      f.r_min_ = std::clamp(lo, clamp_lo_, clamp_hi_);
      f.r_max_ = std::clamp(hi, clamp_lo_, clamp_hi_);
      break;
    }
    case Kind::kRadial: {
      double d_lo = 0, d_hi = 0;
      if (domain.periodic()) {
        d_hi = domain.side() * std::sqrt(0.5);  // the farthest periodic distance
      } else {
        d_lo = DistanceToDomain(domain, origin_);
        // Distance is convex: its maximum over the polygons is at a vertex.
        for (const Segment2& s : domain.boundary()) d_hi = std::max(d_hi, Distance(s.a, origin_));
      }
      const double a = std::clamp(r0_ + slope_ * d_lo, clamp_lo_, clamp_hi_);
      const double b = std::clamp(r0_ + slope_ * d_hi, clamp_lo_, clamp_hi_);
      f.r_min_ = std::min(a, b);
      f.r_max_ = std::max(a, b);
      break;
    }
    case Kind::kGrid: {
      if (domain.periodic()) {
        const double side = domain.side();
        const double tol = kRoundOff * side;
        if (std::abs(extent_.lo.x) > tol || std::abs(extent_.lo.y) > tol ||
            std::abs(extent_.hi.x - side) > tol || std::abs(extent_.hi.y - side) > tol) {
          return absl::InvalidArgumentError(absl::StrCat(
              "a sizing grid on the periodic square must span [0, ", side, "]^2; its extent is [",
              extent_.lo.x, ", ", extent_.hi.x, "] x [", extent_.lo.y, ", ", extent_.hi.y, "]"));
        }
        // Periodic nodes are closer (side / n) and the last column meets the first.
        const double g = MaxGridGradient(values_, nx_, ny_, side / nx_, side / ny_, /*wrap=*/true);
        if (g > 1 + kLipschitzSlack) {
          return LipschitzError("periodic grid gradient magnitude", g);
        }
        f.r_min_ = *std::min_element(values_.begin(), values_.end());
        f.r_max_ = *std::max_element(values_.begin(), values_.end());
        break;
      }
      // Bilinear values lie between the node values of their cell: bound over the nodes of
      // the cells meeting the bbox (clamping outside the extent repeats border nodes).
      const double hx = extent_.width() / (nx_ - 1), hy = extent_.height() / (ny_ - 1);
      auto node_range = [](double lo, double hi, double origin, double h, int n, int* a, int* b) {
        *a = static_cast<int>(std::clamp(std::floor((lo - origin) / h), 0.0, n - 1.0));
        *b = static_cast<int>(std::clamp(std::ceil((hi - origin) / h), 0.0, n - 1.0));
      };
      int i0, i1, j0, j1;
      node_range(bbox.lo.x, bbox.hi.x, extent_.lo.x, hx, nx_, &i0, &i1);
      node_range(bbox.lo.y, bbox.hi.y, extent_.lo.y, hy, ny_, &j0, &j1);
      double lo = std::numeric_limits<double>::infinity();
      double hi = 0;
      for (int j = j0; j <= j1; ++j) {
        for (int i = i0; i <= i1; ++i) {
          lo = std::min(lo, values_[j * nx_ + i]);
          hi = std::max(hi, values_[j * nx_ + i]);
        }
      }
      f.r_min_ = lo;
      f.r_max_ = hi;
      break;
    }
  }
  if (!(f.r_min_ > 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("the sizing function reaches ", f.r_min_, " over the domain; r must be > 0"));
  }
  if (f.r_min_ < kMinLength || f.r_max_ > kMaxLength) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the sizing function ranges over [", f.r_min_, ", ", f.r_max_, "]; radii must lie in [",
        kMinLength, ", ", kMaxLength,
        "]: squared distances at that scale would underflow or overflow; rescale the problem"));
  }
  if (domain.periodic() && f.r_max_ > 0.25 * domain.side()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the largest radius ", f.r_max_, " exceeds 0.25 * torus side = ", 0.25 * domain.side(),
        ": a disk must not wrap onto itself"));
  }
  if (!domain.periodic()) {
    const double diagonal = Length(bbox.hi - bbox.lo);
    if (f.r_max_ > diagonal) {
      return absl::InvalidArgumentError(
          absl::StrCat("the largest radius ", f.r_max_,
                       " exceeds the diagonal of the domain's bounding box ", diagonal));
    }
  }
  return f;
}

double SizingFunction::Radius(Point2 p) const {
  switch (kind_) {
    case Kind::kUniform:
      return radius_;
    case Kind::kLinear:
      return std::clamp(r0_ + Dot(gradient_, p - origin_), clamp_lo_, clamp_hi_);
    case Kind::kRadial: {
      Vector2 d = p - origin_;
      if (period_ > 0) {
        d.x -= period_ * std::nearbyint(d.x / period_);
        d.y -= period_ * std::nearbyint(d.y / period_);
      }
      return std::clamp(r0_ + slope_ * Length(d), clamp_lo_, clamp_hi_);
    }
    case Kind::kGrid: {
      double u, v;
      int i, j, i1, j1;
      if (period_ > 0) {
        // Nodes at (i, j) * side / n, wrapping around.
        u = (p.x - period_ * std::floor(p.x / period_)) * nx_ / period_;
        v = (p.y - period_ * std::floor(p.y / period_)) * ny_ / period_;
        i = std::min(static_cast<int>(u), nx_ - 1);
        j = std::min(static_cast<int>(v), ny_ - 1);
        i1 = i + 1 == nx_ ? 0 : i + 1;
        j1 = j + 1 == ny_ ? 0 : j + 1;
      } else {
        u = std::clamp((p.x - extent_.lo.x) / extent_.width() * (nx_ - 1), 0.0, nx_ - 1.0);
        v = std::clamp((p.y - extent_.lo.y) / extent_.height() * (ny_ - 1), 0.0, ny_ - 1.0);
        i = std::min(static_cast<int>(u), nx_ - 2);
        j = std::min(static_cast<int>(v), ny_ - 2);
        i1 = i + 1;
        j1 = j + 1;
      }
      const double s = std::clamp(u - i, 0.0, 1.0), t = std::clamp(v - j, 0.0, 1.0);
      const double* row0 = &values_[static_cast<size_t>(j) * nx_];
      const double* row1 = &values_[static_cast<size_t>(j1) * nx_];
      const double r =
          (1 - t) * ((1 - s) * row0[i] + s * row0[i1]) + t * ((1 - s) * row1[i] + s * row1[i1]);
      // Keeps round-off from stepping an ulp outside the node-value bounds.
      return std::clamp(r, r_min_, r_max_);
    }
  }
  return radius_;
}

double SizingFunction::InverseSquareIntegral(const Domain& domain) const {
  if (kind_ == Kind::kUniform) return domain.area() / (radius_ * radius_);
  const Box2& b = domain.bounding_box();
  const double hx = b.width() / kIntegralCells, hy = b.height() / kIntegralCells;
  double sum = 0;
  for (int j = 0; j < kIntegralCells; ++j) {
    for (int i = 0; i < kIntegralCells; ++i) {
      const Point2 c{b.lo.x + (i + 0.5) * hx, b.lo.y + (j + 0.5) * hy};
      if (!domain.Contains(c)) continue;
      const double r = Radius(c);
      sum += 1 / (r * r);
    }
  }
  return sum * hx * hy;
}

std::string SizingFunction::ToString() const {
  switch (kind_) {
    case Kind::kUniform:
      return absl::StrCat("uniform r = ", radius_);
    case Kind::kLinear:
      return absl::StrCat("linear r = clamp(", r0_, " + (", gradient_.x, ", ", gradient_.y,
                          ") . (x - (", origin_.x, ", ", origin_.y, ")), ", clamp_lo_, ", ",
                          clamp_hi_, ")");
    case Kind::kRadial:
      return absl::StrCat("radial r = clamp(", r0_, " + ", slope_, " |x - (", origin_.x, ", ",
                          origin_.y, ")|, ", clamp_lo_, ", ", clamp_hi_, ")");
    case Kind::kGrid:
      return absl::StrCat("grid ", nx_, " x ", ny_, " over [", extent_.lo.x, ", ", extent_.hi.x,
                          "] x [", extent_.lo.y, ", ", extent_.hi.y, "], r in [", r_min_, ", ",
                          r_max_, "]", period_ > 0 ? " (periodic)" : "");
  }
  return "";
}

}  // namespace disktune

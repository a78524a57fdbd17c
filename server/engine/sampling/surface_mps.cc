#include "server/engine/sampling/surface_mps.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "server/engine/base/random.h"
#include "server/engine/geometry/geometry.h"
#include "server/engine/geometry/point_grid3.h"

namespace disktune {
namespace {

// The MPS density of the plane (random sequential adsorption jamming), as the planar estimate.
constexpr double kSurfaceMpsDensity = 0.547;

struct Piece {
  Triangle3 t;
  int32_t source = 0;  // the input triangle
};

double LongestSquaredEdge(const Triangle3& t) {
  return std::max(
      {SquaredDistance(t.a, t.b), SquaredDistance(t.b, t.c), SquaredDistance(t.c, t.a)});
}

// Splits needed until every edge is at most r (each split halves the edges).
int SplitsToRadius(const Triangle3& t, double radius) {
  const double ratio = std::sqrt(LongestSquaredEdge(t)) / radius;
  return ratio <= 1 ? 0 : static_cast<int>(std::ceil(std::log2(ratio)));
}

void AppendChildren(const Piece& p, std::vector<Piece>* out) {
  const Point3 ab = Midpoint(p.t.a, p.t.b), bc = Midpoint(p.t.b, p.t.c),
               ca = Midpoint(p.t.c, p.t.a);
  out->push_back({{p.t.a, ab, ca}, p.source});
  out->push_back({{ab, p.t.b, bc}, p.source});
  out->push_back({{ca, bc, p.t.c}, p.source});
  out->push_back({{ab, bc, ca}, p.source});
}

class SurfaceSampler {
 public:
  SurfaceSampler(const SurfaceMesh& mesh, double radius, uint64_t seed, const RunControl& control,
                 const SurfaceMpsOptions& options)
      : mesh_(mesh),
        r_(radius),
        r2_(radius * radius),
        rng_(seed),
        control_(control),
        options_(options),
        grid_(radius) {
    packing_.radius = radius;
  }

  absl::StatusOr<SurfacePacking> Run() {
    FirstPieces();
    for (int level = 0; !pieces_.empty(); ++level) {
      if (control_.ShouldStop()) return control_.StopStatus();
      ThrowDarts();
      if (level == options_.max_levels) break;  // what is left is far below kEps r
      if (absl::Status s = Refine(); !s.ok()) return s;
    }
    return std::move(packing_);
  }

 private:
  void FirstPieces() {
    std::vector<Piece> stack;
    for (int64_t t = 0; t < mesh_.triangle_count(); ++t) {
      stack.push_back({mesh_.triangle(t), static_cast<int32_t>(t)});
      while (!stack.empty()) {
        const Piece p = stack.back();
        stack.pop_back();
        if (LongestSquaredEdge(p.t) <= r2_) {
          pieces_.push_back(p);
        } else {
          AppendChildren(p, &stack);
        }
      }
    }
  }

  // Whether some centre lies strictly within r of x (the dart is a miss).
  bool Covered(Point3 x) const {
    bool covered = false;
    grid_.ForEachNear(x, r_, [&](int32_t id) {
      covered = covered || SquaredDistance(x, packing_.centres[static_cast<size_t>(id)]) < r2_;
    });
    return covered;
  }

  // Whether a single ball holds the whole piece (its three corners).
  bool InsideOneBall(const Triangle3& t) const {
    bool inside = false;
    grid_.ForEachNear(t.a, r_, [&](int32_t id) {
      if (inside) return;
      const Point3 c = packing_.centres[static_cast<size_t>(id)];
      inside = SquaredDistance(t.a, c) <= r2_ && SquaredDistance(t.b, c) <= r2_ &&
               SquaredDistance(t.c, c) <= r2_;
    });
    return inside;
  }

  // Darts uniform over the union of the pieces: a piece by its area, then a point uniform in it
  // (Turk's square-root rule, Graphics Gems I).
  void ThrowDarts() {
    cumulative_.resize(pieces_.size());
    double total = 0;
    for (size_t i = 0; i < pieces_.size(); ++i) {
      total += pieces_[i].t.Area();
      cumulative_[i] = total;
    }
    const auto budget =
        static_cast<int64_t>(options_.darts_per_piece * static_cast<double>(pieces_.size())) + 1;
    for (int64_t d = 0; d < budget; ++d) {
      const double u = rng_.Uniform() * total;
      const size_t k = std::min<size_t>(
          static_cast<size_t>(std::upper_bound(cumulative_.begin(), cumulative_.end(), u) -
                              cumulative_.begin()),
          pieces_.size() - 1);
      const Piece& p = pieces_[k];
      const double s = std::sqrt(rng_.Uniform());
      const double v = rng_.Uniform();
      const Point3 x = p.t.a + (s * (1 - v)) * (p.t.b - p.t.a) + (s * v) * (p.t.c - p.t.a);
      if (Covered(x)) continue;
      const auto id = static_cast<int32_t>(packing_.centres.size());
      packing_.centres.push_back(x);
      packing_.triangles.push_back(p.source);
      grid_.Insert(id, x);
    }
  }

  absl::Status Refine() {
    next_.clear();
    for (const Piece& p : pieces_) {
      if (InsideOneBall(p.t)) continue;
      const size_t first = next_.size();
      AppendChildren(p, &next_);
      // Keep the children no single ball holds.
      size_t kept = first;
      for (size_t i = first; i < next_.size(); ++i) {
        if (!InsideOneBall(next_[i].t)) next_[kept++] = next_[i];
      }
      next_.resize(kept);
      if (static_cast<double>(next_.size()) > kMaxSurfaceMpsPieces) {
        return absl::ResourceExhaustedError(absl::StrCat(
            "the surface sampler's pieces exceed ", kMaxSurfaceMpsPieces, "; use a larger radius"));
      }
    }
    pieces_.swap(next_);
    return absl::OkStatus();
  }

  const SurfaceMesh& mesh_;
  const double r_;
  const double r2_;
  Xoshiro256PlusPlus rng_;
  const RunControl& control_;
  const SurfaceMpsOptions options_;
  PointGrid3 grid_;
  SurfacePacking packing_;
  std::vector<Piece> pieces_;
  std::vector<Piece> next_;
  std::vector<double> cumulative_;
};

}  // namespace

double EstimateSurfaceMpsDiskCount(const SurfaceMesh& mesh, double radius) {
  return kSurfaceMpsDensity * mesh.area() * 4 / (std::numbers::pi * radius * radius);
}

double EstimateSurfaceMpsPieces(const SurfaceMesh& mesh, double radius) {
  double pieces = 0;
  for (int64_t t = 0; t < mesh.triangle_count(); ++t) {
    pieces += std::ldexp(1.0, 2 * std::min(SplitsToRadius(mesh.triangle(t), radius), 500));
  }
  return pieces;
}

absl::StatusOr<SurfacePacking> SampleSurfaceMaximalPoissonDisks(const SurfaceMesh& mesh,
                                                                double radius, uint64_t seed,
                                                                const RunControl& control,
                                                                const SurfaceMpsOptions& options) {
  if (!std::isfinite(radius) || radius < kMinLength || radius > kMaxLength) {
    return absl::InvalidArgumentError(absl::StrCat("the radius must be finite and in [", kMinLength,
                                                   ", ", kMaxLength, "], got ", radius));
  }
  if (const double pieces = EstimateSurfaceMpsPieces(mesh, radius);
      !(pieces <= kMaxSurfaceMpsPieces)) {
    return absl::ResourceExhaustedError(
        absl::StrCat("sampling this surface with r = ", radius, " needs ", pieces,
                     " pieces of edge <= r; at most ", kMaxSurfaceMpsPieces,
                     " are allowed; use a larger radius (the mesh's triangles are too large or too "
                     "thin for it)"));
  }
  return SurfaceSampler(mesh, radius, seed, control, options).Run();
}

}  // namespace disktune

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

// Variable sizing (per-vertex radii, linear over each input triangle): the same flat list of
// pieces, each carrying its corners' radii (the sizing is linear on a piece, so a midpoint's
// radius is the mean of its ends'). The first pieces have edges at most their smallest corner
// radius (the local smallest radius); a dart x is a miss when some centre's disk holds it
// (|x - p_j| < r_j), else it becomes a centre of radius r(x), which is then conflict-free
// (|x - p_j| >= r_j >= min(r_j, r(x))); a piece is dropped when one disk holds its three corners.
// The hashed grid has cells of the largest radius R, the reach of every coverage query.
struct VariablePiece {
  Triangle3 t;
  double ra = 0, rb = 0, rc = 0;  // the sizing at a, b, c
  int32_t source = 0;
};

double SmallestCorner(const VariablePiece& p) { return std::min({p.ra, p.rb, p.rc}); }

void AppendVariableChildren(const VariablePiece& p, std::vector<VariablePiece>* out) {
  const Point3 ab = Midpoint(p.t.a, p.t.b), bc = Midpoint(p.t.b, p.t.c),
               ca = Midpoint(p.t.c, p.t.a);
  const double rab = 0.5 * (p.ra + p.rb), rbc = 0.5 * (p.rb + p.rc), rca = 0.5 * (p.rc + p.ra);
  out->push_back({{p.t.a, ab, ca}, p.ra, rab, rca, p.source});
  out->push_back({{ab, p.t.b, bc}, rab, p.rb, rbc, p.source});
  out->push_back({{ca, bc, p.t.c}, rca, rbc, p.rc, p.source});
  out->push_back({{ab, bc, ca}, rab, rbc, rca, p.source});
}

VariablePiece FirstVariablePiece(const SurfaceSizing& sizing, int64_t t) {
  const MeshTriangle& v = sizing.mesh().triangles()[static_cast<size_t>(t)];
  const std::vector<double>& r = sizing.radii();
  return {sizing.mesh().triangle(t), r[static_cast<size_t>(v[0])], r[static_cast<size_t>(v[1])],
          r[static_cast<size_t>(v[2])], static_cast<int32_t>(t)};
}

// The sampler's radius policies: what a piece carries, how far a first piece may reach, each
// centre's radius and what is recorded with a new centre. Uniform: r everywhere.
class UniformRadius {
 public:
  using PieceType = Piece;
  UniformRadius(const SurfaceMesh& mesh, double radius)
      : mesh_(mesh), r_(radius), r2_(radius * radius) {}

  int64_t triangle_count() const { return mesh_.triangle_count(); }
  Piece FirstPiece(int64_t t) const { return {mesh_.triangle(t), static_cast<int32_t>(t)}; }
  // The squared length a first piece's edges may not exceed.
  double FirstEdgeLimit2(const Piece&) const { return r2_; }
  static void Split(const Piece& p, std::vector<Piece>* out) { AppendChildren(p, out); }
  // The reach of every coverage query (the grid's cell side).
  double reach() const { return r_; }
  double SquaredRadius(const SurfacePacking&, int32_t) const { return r2_; }
  void Accept(const Piece&, Point3, SurfacePacking*) const {}
  void Finish(SurfacePacking* packing) const { packing->radius = r_; }
  static constexpr const char* kLarger = "a larger radius";

 private:
  const SurfaceMesh& mesh_;
  const double r_;
  const double r2_;
};

// Variable: r(x) from the sizing, queries reaching the largest radius R.
class VariableRadius {
 public:
  using PieceType = VariablePiece;
  explicit VariableRadius(const SurfaceSizing& sizing)
      : sizing_(sizing), big_(sizing.max_radius()) {}

  int64_t triangle_count() const { return sizing_.mesh().triangle_count(); }
  VariablePiece FirstPiece(int64_t t) const { return FirstVariablePiece(sizing_, t); }
  double FirstEdgeLimit2(const VariablePiece& p) const {
    const double r = SmallestCorner(p);
    return r * r;
  }
  static void Split(const VariablePiece& p, std::vector<VariablePiece>* out) {
    AppendVariableChildren(p, out);
  }
  double reach() const { return big_; }
  double SquaredRadius(const SurfacePacking& packing, int32_t id) const {
    const double r = packing.radii[static_cast<size_t>(id)];
    return r * r;
  }
  void Accept(const VariablePiece& p, Point3 x, SurfacePacking* packing) const {
    packing->radii.push_back(sizing_.RadiusAt(p.source, x));
  }
  // The packing's radius: its smallest.
  void Finish(SurfacePacking* packing) const {
    packing->radius = packing->radii.empty()
                          ? sizing_.min_radius()
                          : *std::min_element(packing->radii.begin(), packing->radii.end());
  }
  static constexpr const char* kLarger = "larger radii";

 private:
  const SurfaceSizing& sizing_;
  const double big_;
};

// One sampler for both policies (a template, so that the uniform one pays nothing for the
// variable one's radii).
template <typename Radius>
class SurfaceSampler {
 public:
  using SamplerPiece = typename Radius::PieceType;

  SurfaceSampler(Radius radius, uint64_t seed, const RunControl& control,
                 const SurfaceMpsOptions& options)
      : radius_(std::move(radius)),
        rng_(seed),
        control_(control),
        options_(options),
        grid_(radius_.reach()) {}

  absl::StatusOr<SurfacePacking> Run() {
    FirstPieces();
    for (int level = 0; !pieces_.empty(); ++level) {
      if (control_.ShouldStop()) return control_.StopStatus();
      ThrowDarts();
      if (level == options_.max_levels) break;  // what is left is far below kEps r
      if (absl::Status s = Refine(); !s.ok()) return s;
    }
    radius_.Finish(&packing_);
    return std::move(packing_);
  }

 private:
  void FirstPieces() {
    std::vector<SamplerPiece> stack;
    for (int64_t t = 0; t < radius_.triangle_count(); ++t) {
      stack.push_back(radius_.FirstPiece(t));
      while (!stack.empty()) {
        const SamplerPiece p = stack.back();
        stack.pop_back();
        if (LongestSquaredEdge(p.t) <= radius_.FirstEdgeLimit2(p)) {
          pieces_.push_back(p);
        } else {
          Radius::Split(p, &stack);
        }
      }
    }
  }

  // Whether some disk holds x strictly (|x - p_j| < r_j: the dart is a miss).
  bool Covered(Point3 x) const {
    bool covered = false;
    grid_.ForEachNear(x, radius_.reach(), [&](int32_t id) {
      covered = covered || SquaredDistance(x, packing_.centres[static_cast<size_t>(id)]) <
                               radius_.SquaredRadius(packing_, id);
    });
    return covered;
  }

  // Whether a single disk holds the whole piece (its three corners).
  bool InsideOneBall(const Triangle3& t) const {
    bool inside = false;
    grid_.ForEachNear(t.a, radius_.reach(), [&](int32_t id) {
      if (inside) return;
      const Point3 c = packing_.centres[static_cast<size_t>(id)];
      const double r2 = radius_.SquaredRadius(packing_, id);
      inside = SquaredDistance(t.a, c) <= r2 && SquaredDistance(t.b, c) <= r2 &&
               SquaredDistance(t.c, c) <= r2;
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
      const SamplerPiece& p = pieces_[k];
      const double s = std::sqrt(rng_.Uniform());
      const double v = rng_.Uniform();
      const Point3 x = p.t.a + (s * (1 - v)) * (p.t.b - p.t.a) + (s * v) * (p.t.c - p.t.a);
      if (Covered(x)) continue;
      const auto id = static_cast<int32_t>(packing_.centres.size());
      packing_.centres.push_back(x);
      packing_.triangles.push_back(p.source);
      radius_.Accept(p, x, &packing_);
      grid_.Insert(id, x);
    }
  }

  absl::Status Refine() {
    next_.clear();
    for (const SamplerPiece& p : pieces_) {
      if (InsideOneBall(p.t)) continue;
      const size_t first = next_.size();
      Radius::Split(p, &next_);
      // Keep the children no single disk holds.
      size_t kept = first;
      for (size_t i = first; i < next_.size(); ++i) {
        if (!InsideOneBall(next_[i].t)) next_[kept++] = next_[i];
      }
      next_.resize(kept);
      if (static_cast<double>(next_.size()) > kMaxSurfaceMpsPieces) {
        return absl::ResourceExhaustedError(absl::StrCat("the surface sampler's pieces exceed ",
                                                         kMaxSurfaceMpsPieces, "; use ",
                                                         Radius::kLarger));
      }
    }
    pieces_.swap(next_);
    return absl::OkStatus();
  }

  const Radius radius_;
  Xoshiro256PlusPlus rng_;
  const RunControl& control_;
  const SurfaceMpsOptions options_;
  PointGrid3 grid_;
  SurfacePacking packing_;
  std::vector<SamplerPiece> pieces_;
  std::vector<SamplerPiece> next_;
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
  return SurfaceSampler<UniformRadius>(UniformRadius(mesh, radius), seed, control, options).Run();
}

double EstimateSurfaceMpsDiskCount(const SurfaceSizing& sizing) {
  // The integral of 1 / r^2 over S, by its mean at each triangle's corners.
  const SurfaceMesh& mesh = sizing.mesh();
  double sum = 0;
  for (int64_t t = 0; t < mesh.triangle_count(); ++t) {
    const VariablePiece p = FirstVariablePiece(sizing, t);
    sum += mesh.triangle_area(t) * (1 / (p.ra * p.ra) + 1 / (p.rb * p.rb) + 1 / (p.rc * p.rc)) / 3;
  }
  return kSurfaceMpsDensity * 4 / std::numbers::pi * sum;
}

double EstimateSurfaceMpsPieces(const SurfaceSizing& sizing) {
  const SurfaceMesh& mesh = sizing.mesh();
  double pieces = 0;
  for (int64_t t = 0; t < mesh.triangle_count(); ++t) {
    const VariablePiece p = FirstVariablePiece(sizing, t);
    pieces += std::ldexp(1.0, 2 * std::min(SplitsToRadius(p.t, SmallestCorner(p)), 500));
  }
  return pieces;
}

absl::StatusOr<SurfacePacking> SampleSurfaceMaximalPoissonDisks(const SurfaceSizing& sizing,
                                                                uint64_t seed,
                                                                const RunControl& control,
                                                                const SurfaceMpsOptions& options) {
  if (const double pieces = EstimateSurfaceMpsPieces(sizing); !(pieces <= kMaxSurfaceMpsPieces)) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "sampling this surface with radii from ", sizing.min_radius(), " to ", sizing.max_radius(),
        " needs ", pieces, " pieces of edge <= r; at most ", kMaxSurfaceMpsPieces,
        " are allowed; use larger radii (the mesh's triangles are too large or too thin for "
        "them)"));
  }
  return SurfaceSampler<VariableRadius>(VariableRadius(sizing), seed, control, options).Run();
}

}  // namespace disktune

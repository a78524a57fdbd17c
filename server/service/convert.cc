#include "server/service/convert.h"

#include <chrono>
#include <cmath>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "server/engine/base/status_macros.h"
#include "server/engine/tuning/tuning_phase.h"
#include "server/service/status_util.h"

namespace disktune {
namespace {

// Rewraps an engine error so the caller sees which field it came from; keeps the code.
absl::Status Prefixed(const absl::Status& status, absl::string_view path) {
  return absl::Status(status.code(), absl::StrCat(path, ": ", status.message()));
}

absl::Status RequireFinite(double value, absl::string_view path, absl::string_view field) {
  if (!std::isfinite(value)) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ".", field, " must be a finite number, got ", value));
  }
  return absl::OkStatus();
}

absl::Status RequirePositive(double value, absl::string_view path, absl::string_view field) {
  if (absl::Status s = RequireFinite(value, path, field); !s.ok()) return s;
  if (!(value > 0)) {
    return absl::InvalidArgumentError(absl::StrCat(path, ".", field, " must be > 0, got ", value));
  }
  return absl::OkStatus();
}

// 0 < r_min <= r_max, both finite.
absl::Status RequireClamps(double r_min, double r_max, absl::string_view path) {
  if (absl::Status s = RequirePositive(r_min, path, "r_min"); !s.ok()) return s;
  if (absl::Status s = RequirePositive(r_max, path, "r_max"); !s.ok()) return s;
  if (r_max < r_min) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ".r_max must be >= r_min, got r_min = ", r_min, ", r_max = ", r_max));
  }
  return absl::OkStatus();
}

absl::StatusOr<SizingFunction> LinearFromProto(const v1::LinearSizing& p, absl::string_view path) {
  for (const auto& [value, field] :
       {std::pair{p.origin_x(), "origin_x"}, std::pair{p.origin_y(), "origin_y"},
        std::pair{p.r0(), "r0"}, std::pair{p.gradient_x(), "gradient_x"},
        std::pair{p.gradient_y(), "gradient_y"}}) {
    if (absl::Status s = RequireFinite(value, path, field); !s.ok()) return s;
  }
  if (absl::Status s = RequireClamps(p.r_min(), p.r_max(), path); !s.ok()) return s;
  const double slope = std::hypot(p.gradient_x(), p.gradient_y());
  if (slope > 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        path,
        " gradient (gradient_x, gradient_y) must have length <= 1 (r must be 1-Lipschitz), "
        "got length ",
        slope));
  }
  absl::StatusOr<SizingFunction> sizing = SizingFunction::Linear(
      {p.origin_x(), p.origin_y()}, p.r0(), {p.gradient_x(), p.gradient_y()}, p.r_min(), p.r_max());
  if (!sizing.ok()) return Prefixed(sizing.status(), path);
  return sizing;
}

absl::StatusOr<SizingFunction> RadialFromProto(const v1::RadialSizing& p, absl::string_view path) {
  for (const auto& [value, field] :
       {std::pair{p.center_x(), "center_x"}, std::pair{p.center_y(), "center_y"},
        std::pair{p.r_center(), "r_center"}, std::pair{p.slope(), "slope"}}) {
    if (absl::Status s = RequireFinite(value, path, field); !s.ok()) return s;
  }
  if (absl::Status s = RequireClamps(p.r_min(), p.r_max(), path); !s.ok()) return s;
  if (std::abs(p.slope()) > 1) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ".slope must be in [-1, 1] (r must be 1-Lipschitz), got ", p.slope()));
  }
  absl::StatusOr<SizingFunction> sizing = SizingFunction::Radial(
      {p.center_x(), p.center_y()}, p.r_center(), p.slope(), p.r_min(), p.r_max());
  if (!sizing.ok()) return Prefixed(sizing.status(), path);
  return sizing;
}

absl::StatusOr<SizingFunction> GridFromProto(const v1::GridSizing& p, const Domain& domain,
                                             absl::string_view path) {
  if (p.nx() < 1 || p.ny() < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        path, ".nx and ", path, ".ny must be >= 1, got nx = ", p.nx(), ", ny = ", p.ny()));
  }
  const int64_t nodes = int64_t{p.nx()} * p.ny();
  if (nodes > kMaxGridNodes) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ".nx * ", path, ".ny must be <= ", kMaxGridNodes, ", got ", nodes));
  }
  if (p.values_size() != nodes) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ".values must hold nx * ny = ", nodes, " radii, got ", p.values_size()));
  }
  for (int k = 0; k < p.values_size(); ++k) {
    if (absl::Status s = RequirePositive(p.values(k), path, absl::StrCat("values[", k, "]"));
        !s.ok()) {
      return s;
    }
  }
  Box2 extent = domain.bounding_box();
  if (!domain.periodic()) {
    for (const auto& [value, field] :
         {std::pair{p.min_x(), "min_x"}, std::pair{p.min_y(), "min_y"},
          std::pair{p.max_x(), "max_x"}, std::pair{p.max_y(), "max_y"}}) {
      if (absl::Status s = RequireFinite(value, path, field); !s.ok()) return s;
    }
    if (!(p.max_x() > p.min_x()) || !(p.max_y() > p.min_y())) {
      return absl::InvalidArgumentError(
          absl::StrCat(path, " extent must have max_x > min_x and max_y > min_y, got [", p.min_x(),
                       ", ", p.max_x(), "] x [", p.min_y(), ", ", p.max_y(), "]"));
    }
    extent = Box2{{p.min_x(), p.min_y()}, {p.max_x(), p.max_y()}};
  }
  absl::StatusOr<SizingFunction> sizing = SizingFunction::Grid(
      extent, p.nx(), p.ny(), std::vector<double>(p.values().begin(), p.values().end()));
  if (!sizing.ok()) return Prefixed(sizing.status(), path);
  return sizing;
}

}  // namespace

absl::StatusOr<TuningPhase> PhaseFromProto(v1::TunePhase phase) {
  switch (phase) {
    case v1::TUNE_PHASE_INJECT_VOID_DIAMETER:
      return TuningPhase::kInjectVoidDiameter;
    case v1::TUNE_PHASE_INJECT_NEIGHBOR_REPELLER:
      return TuningPhase::kInjectNeighborRepeller;
    case v1::TUNE_PHASE_INJECT_CRYSTAL_GROWTH:
      return TuningPhase::kInjectCrystalGrowth;
    case v1::TUNE_PHASE_EJECT_VOID_DIAMETER:
      return TuningPhase::kEjectVoidDiameter;
    case v1::TUNE_PHASE_EJECT_NEIGHBOR_ATTRACTOR:
      return TuningPhase::kEjectNeighborAttractor;
    case v1::TUNE_PHASE_EJECT_CRYSTAL_GROWTH:
      return TuningPhase::kEjectCrystalGrowth;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("phase must be TUNE_PHASE_UNSPECIFIED (automatic) or one of the six "
                       "phases of TunePhase (1 to 6), got ",
                       static_cast<int>(phase)));
  }
}

v1::TunePhase PhaseToProto(TuningPhase phase) {
  switch (phase) {
    case TuningPhase::kInjectVoidDiameter:
      return v1::TUNE_PHASE_INJECT_VOID_DIAMETER;
    case TuningPhase::kInjectNeighborRepeller:
      return v1::TUNE_PHASE_INJECT_NEIGHBOR_REPELLER;
    case TuningPhase::kInjectCrystalGrowth:
      return v1::TUNE_PHASE_INJECT_CRYSTAL_GROWTH;
    case TuningPhase::kEjectVoidDiameter:
      return v1::TUNE_PHASE_EJECT_VOID_DIAMETER;
    case TuningPhase::kEjectNeighborAttractor:
      return v1::TUNE_PHASE_EJECT_NEIGHBOR_ATTRACTOR;
    case TuningPhase::kEjectCrystalGrowth:
      return v1::TUNE_PHASE_EJECT_CRYSTAL_GROWTH;
  }
  return v1::TUNE_PHASE_UNSPECIFIED;
}

v1::StopReason StopReasonToProto(TuningStop stop) {
  switch (stop) {
    case TuningStop::kTargetReached:
      return v1::STOP_REASON_TARGET_REACHED;
    case TuningStop::kSaturated:
      return v1::STOP_REASON_SATURATED;
    case TuningStop::kBudgetExhausted:
      return v1::STOP_REASON_BUDGET_EXHAUSTED;
    case TuningStop::kCancelled:
    case TuningStop::kDeadlineExceeded:
      // These end the call with a status instead of a final message.
      break;
  }
  return v1::STOP_REASON_UNSPECIFIED;
}

absl::StatusOr<Domain> DomainFromProto(const v1::Domain& proto, absl::string_view path) {
  switch (proto.kind_case()) {
    case v1::Domain::kPeriodicSquare: {
      const std::string field = absl::StrCat(path, ".periodic_square");
      if (absl::Status s = RequirePositive(proto.periodic_square().side(), field, "side");
          !s.ok()) {
        return s;
      }
      absl::StatusOr<Domain> domain = Domain::PeriodicSquare(proto.periodic_square().side());
      if (!domain.ok()) return Prefixed(domain.status(), field);
      return domain;
    }
    case v1::Domain::kPolygon: {
      const std::string field = absl::StrCat(path, ".polygon.wkt");
      const std::string& wkt = proto.polygon().wkt();
      if (wkt.empty()) {
        return absl::InvalidArgumentError(
            absl::StrCat(field, " must not be empty; give a POLYGON or MULTIPOLYGON in WKT"));
      }
      if (wkt.size() > kMaxWktBytes) {
        return absl::InvalidArgumentError(
            absl::StrCat(field, " must be at most ", kMaxWktBytes, " bytes, got ", wkt.size()));
      }
      absl::StatusOr<Domain> domain = Domain::FromWkt(wkt);
      if (!domain.ok()) return Prefixed(domain.status(), field);
      return domain;
    }
    case v1::Domain::kSurfaceMesh: {
      const std::string field = absl::StrCat(path, ".surface_mesh");
      if (absl::Status s = SurfaceMeshFromProto(proto.surface_mesh(), field).status(); !s.ok()) {
        return s;
      }
      return absl::UnimplementedError(
          absl::StrCat(field,
                       " is a valid surface, but this server does not sample surface domains yet; "
                       "use periodic_square or polygon"));
    }
    case v1::Domain::KIND_NOT_SET:
      break;
  }
  return absl::InvalidArgumentError(
      absl::StrCat(path, " is required: set periodic_square, polygon or surface_mesh"));
}

absl::StatusOr<SurfaceMesh> SurfaceMeshFromProto(const v1::SurfaceMesh& proto,
                                                 absl::string_view path) {
  const int coordinates = proto.vertex_coordinates_size();
  const int indices = proto.triangle_indices_size();
  // The caps first, from the sizes alone.
  if (coordinates > 3 * kMaxSurfaceVertices) {
    return absl::InvalidArgumentError(absl::StrCat(path, ".vertex_coordinates holds ",
                                                   coordinates / 3, " vertices; at most ",
                                                   kMaxSurfaceVertices, " are accepted"));
  }
  if (indices > 3 * kMaxSurfaceTriangles) {
    return absl::InvalidArgumentError(absl::StrCat(path, ".triangle_indices holds ", indices / 3,
                                                   " triangles; at most ", kMaxSurfaceTriangles,
                                                   " are accepted"));
  }
  if (coordinates % 3 != 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        path, ".vertex_coordinates must hold x, y, z for each vertex (a multiple of 3), got ",
        coordinates, " values"));
  }
  if (indices % 3 != 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        path, ".triangle_indices must hold three indices for each triangle (a multiple of 3), got ",
        indices, " values"));
  }
  std::vector<Point3> vertices(static_cast<size_t>(coordinates / 3));
  for (size_t i = 0; i < vertices.size(); ++i) {
    const int k = static_cast<int>(3 * i);
    vertices[i] = {proto.vertex_coordinates(k), proto.vertex_coordinates(k + 1),
                   proto.vertex_coordinates(k + 2)};
  }
  std::vector<MeshTriangle> triangles(static_cast<size_t>(indices / 3));
  for (size_t t = 0; t < triangles.size(); ++t) {
    const int k = static_cast<int>(3 * t);
    triangles[t] = {proto.triangle_indices(k), proto.triangle_indices(k + 1),
                    proto.triangle_indices(k + 2)};
  }
  absl::StatusOr<SurfaceMesh> mesh = SurfaceMesh::Create(std::move(vertices), std::move(triangles));
  if (!mesh.ok()) return Prefixed(mesh.status(), path);
  return mesh;
}

absl::StatusOr<double> SurfaceRadiusFromProto(const v1::Sizing& proto, absl::string_view path) {
  switch (proto.kind_case()) {
    case v1::Sizing::kUniform: {
      const std::string field = absl::StrCat(path, ".uniform");
      RETURN_IF_ERROR(RequirePositive(proto.uniform().radius(), field, "radius"));
      const double r = proto.uniform().radius();
      if (r < kMinLength || r > kMaxLength) {
        return absl::InvalidArgumentError(absl::StrCat(field, ".radius must lie in [", kMinLength,
                                                       ", ", kMaxLength, "], got ", r));
      }
      return r;
    }
    case v1::Sizing::KIND_NOT_SET:
      return absl::InvalidArgumentError(absl::StrCat(
          path, " is required: set uniform or per_vertex (surface domains take those sizings)"));
    case v1::Sizing::kPerVertex:
      return absl::InvalidArgumentError(
          absl::StrCat(path, ".per_vertex: this surface session takes one radius (uniform)"));
    default:
      return absl::UnimplementedError(absl::StrCat(
          path, ": surface domains take uniform or per_vertex sizing only for now; set ", path,
          ".uniform or ", path, ".per_vertex"));
  }
}

absl::StatusOr<SurfaceSessionSizing> SurfaceSizingFromProto(const v1::Sizing& proto,
                                                            const SurfaceMesh& mesh,
                                                            absl::string_view path) {
  if (proto.kind_case() != v1::Sizing::kPerVertex) {
    ASSIGN_OR_RETURN(const double radius, SurfaceRadiusFromProto(proto, path));
    return SurfaceSessionSizing{radius, std::nullopt};
  }
  const std::string field = absl::StrCat(path, ".per_vertex.radii");
  const auto& radii = proto.per_vertex().radii();
  // The count first, before any work: one radius per mesh vertex.
  if (static_cast<size_t>(radii.size()) != mesh.vertices().size()) {
    return absl::InvalidArgumentError(absl::StrCat(field, " holds ", radii.size(),
                                                   " radii; give one per mesh vertex (",
                                                   mesh.vertices().size(), ")"));
  }
  absl::StatusOr<SurfaceSizing> sizing =
      SurfaceSizing::Create(mesh, std::vector<double>(radii.begin(), radii.end()));
  if (!sizing.ok()) return Prefixed(sizing.status(), field);
  const double smallest = sizing->min_radius();
  return SurfaceSessionSizing{smallest, *std::move(sizing)};
}

void SurfaceStatsToProto(const SurfacePackingStats& stats, int64_t revision, double verify_seconds,
                         v1::PackingStats* out) {
  StatsToProto(stats.stats, revision, verify_seconds, out);
  out->set_max_gap_x(stats.max_gap_point.x);
  out->set_max_gap_y(stats.max_gap_point.y);
  out->set_max_gap_z(stats.max_gap_point.z);
}

absl::StatusOr<SizingFunction> SizingFromProto(const v1::Sizing& proto, const Domain& domain,
                                               absl::string_view path) {
  switch (proto.kind_case()) {
    case v1::Sizing::kUniform: {
      const std::string field = absl::StrCat(path, ".uniform");
      if (absl::Status s = RequirePositive(proto.uniform().radius(), field, "radius"); !s.ok()) {
        return s;
      }
      absl::StatusOr<SizingFunction> sizing = SizingFunction::Uniform(proto.uniform().radius());
      if (!sizing.ok()) return Prefixed(sizing.status(), field);
      return sizing;
    }
    case v1::Sizing::kLinear:
      return LinearFromProto(proto.linear(), absl::StrCat(path, ".linear"));
    case v1::Sizing::kRadial:
      return RadialFromProto(proto.radial(), absl::StrCat(path, ".radial"));
    case v1::Sizing::kGrid:
      return GridFromProto(proto.grid(), domain, absl::StrCat(path, ".grid"));
    case v1::Sizing::kPerVertex:
      return absl::InvalidArgumentError(absl::StrCat(
          path,
          ".per_vertex needs a surface domain (domain.surface_mesh); planar domains take "
          "uniform, linear, radial or grid"));
    case v1::Sizing::KIND_NOT_SET:
      break;
  }
  return absl::InvalidArgumentError(
      absl::StrCat(path, " is required: set uniform, linear, radial or grid"));
}

namespace {

// The budgets every Tune objective shares.
absl::Status BudgetsFromProto(const v1::TuneRequest& request, int64_t* max_attempts,
                              int64_t* max_changes, std::chrono::nanoseconds* max_duration) {
  if (request.max_attempts() < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "max_attempts must be >= 0 (0 means no budget), got ", request.max_attempts()));
  }
  if (request.max_changes() < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_changes must be >= 0 (0 means no budget), got ", request.max_changes()));
  }
  const double seconds = request.max_seconds();
  if (!(seconds >= 0 && seconds <= kMaxTuneSeconds)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("max_seconds must be in [0, %.0f] seconds (0 means no budget), got %.17g",
                        kMaxTuneSeconds, seconds));
  }
  *max_attempts = request.max_attempts();
  *max_changes = request.max_changes();
  *max_duration =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(seconds));
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<TuningOptions> TuningOptionsFromProto(const v1::TuneRequest& request) {
  TuningOptions options;
  const double target = request.target_density();
  // A fibre target is converted to the density once the session is known (fibre_convert.h).
  const bool fibre_target = request.target_fibre_volume_fraction() != 0 && target == 0;
  // Negated so that NaN fails too.
  if (!fibre_target && !(target >= kSparsestDensity && target <= kDensestDensity)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "target_density must be a density in [%.17g, %.17g] (the sparsest and densest maximal "
        "packings, triangular lattices of side sqrt(3) r and r), got %.17g",
        kSparsestDensity, kDensestDensity, target));
  }
  options.target_density = target;
  if (request.phase() != v1::TUNE_PHASE_UNSPECIFIED) {
    absl::StatusOr<TuningPhase> phase = PhaseFromProto(request.phase());
    if (!phase.ok()) return phase.status();
    options.phase = *phase;
  }
  RETURN_IF_ERROR(BudgetsFromProto(request, &options.max_attempts, &options.max_changes,
                                   &options.max_duration));
  return options;
}

absl::StatusOr<bool> NonObtuseObjective(const v1::TuneRequest& request) {
  switch (request.objective()) {
    case v1::TUNE_OBJECTIVE_UNSPECIFIED:
    case v1::TUNE_OBJECTIVE_DENSITY:
      return false;
    case v1::TUNE_OBJECTIVE_NON_OBTUSE:
      return true;
    default:
      return absl::InvalidArgumentError(absl::StrCat(
          "objective must be TUNE_OBJECTIVE_DENSITY or TUNE_OBJECTIVE_NON_OBTUSE, got ",
          static_cast<int>(request.objective())));
  }
}

absl::StatusOr<NonObtuseOptions> NonObtuseOptionsFromProto(const v1::TuneRequest& request) {
  if (request.target_density() != 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "target_density must be unset (0) with TUNE_OBJECTIVE_NON_OBTUSE, which tunes for a mesh "
        "without obtuse triangles, not for a density; got %.17g",
        request.target_density()));
  }
  if (request.phase() != v1::TUNE_PHASE_UNSPECIFIED) {
    return absl::InvalidArgumentError(
        "phase must be TUNE_PHASE_UNSPECIFIED with TUNE_OBJECTIVE_NON_OBTUSE (it runs relocation, "
        "ejection and injection in the paper's order)");
  }
  NonObtuseOptions options;
  RETURN_IF_ERROR(BudgetsFromProto(request, &options.max_attempts, &options.max_changes,
                                   &options.max_duration));
  return options;
}

void StatsToProto(const PackingStats& stats, int64_t revision, double verify_seconds,
                  v1::PackingStats* out) {
  out->set_disk_count(stats.disk_count);
  out->set_density(stats.density);
  out->set_conflict_free(stats.conflict_free);
  out->set_maximal(stats.maximal);
  out->set_min_distance_ratio(stats.min_distance_ratio);
  out->set_max_gap_ratio(stats.max_gap_ratio);
  out->set_conflict_count(stats.conflict_count);
  out->set_max_gap_x(stats.max_gap_point.x);
  out->set_max_gap_y(stats.max_gap_point.y);
  out->set_revision(revision);
  out->set_verify_seconds(verify_seconds);
}

void HistogramToProto(const Histogram& histogram, v1::Histogram* out) {
  out->set_lo(histogram.lo);
  out->set_hi(histogram.hi);
  out->mutable_counts()->Add(histogram.counts.begin(), histogram.counts.end());
}

void MeshQualityToProto(const MeshQuality& quality, v1::MeshQuality* out) {
  out->set_vertex_count(quality.vertex_count);
  out->set_triangle_count(quality.triangle_count);
  out->set_edge_count(quality.edge_count);
  out->set_boundary_edge_count(quality.boundary_edge_count);
  out->set_min_angle_deg(quality.min_angle_deg);
  out->set_max_angle_deg(quality.max_angle_deg);
  out->set_mean_min_angle_deg(quality.mean_min_angle_deg);
  out->set_obtuse_count(quality.obtuse_count);
  out->set_min_edge_length(quality.min_edge_length);
  out->set_max_edge_length(quality.max_edge_length);
  out->set_mean_edge_length(quality.mean_edge_length);
  out->set_l_min(quality.l_min);
  HistogramToProto(quality.angles, out->mutable_angle_histogram());
  HistogramToProto(quality.edge_lengths, out->mutable_edge_length_histogram());
  out->set_edge_length_unit(quality.edge_length_unit);
  out->set_voronoi_cell_count(quality.voronoi_cell_count);
  out->set_mean_voronoi_aspect(quality.mean_voronoi_aspect);
  out->set_max_voronoi_aspect(quality.max_voronoi_aspect);
  HistogramToProto(quality.voronoi_aspects, out->mutable_voronoi_aspect_histogram());
}

void ReferenceComparisonToProto(const ReferenceComparison& comparison,
                                v1::ReferenceComparison* out) {
  out->set_initial_vertex_count(comparison.initial_vertex_count);
  out->set_vertex_count(comparison.vertex_count);
  out->set_vertex_count_change_percent(comparison.vertex_count_change_percent);
  if (comparison.distance.has_value()) {
    const PointSetDistance& d = *comparison.distance;
    out->set_hausdorff_percent(d.percent(d.hausdorff));
    out->set_rms_percent(d.percent(d.rms));
    out->set_directed_hausdorff_percent(d.percent(d.a_to_b.max));
    out->set_directed_rms_percent(d.percent(d.a_to_b.rms));
  }
}

namespace {

// What the progress of every Tune objective has.
template <typename Progress>
void CountersToProto(const Progress& progress, int64_t revision, v1::TuneProgress* out) {
  out->set_attempts(progress.attempts);
  out->set_applied(progress.applied);
  out->set_injected(progress.injected);
  out->set_ejected(progress.ejected);
  out->set_moved(progress.moved);
  out->set_disk_count(progress.disk_count);
  out->set_density(progress.density);
  out->set_elapsed_seconds(progress.elapsed_seconds);
  out->set_revision(revision);
}

}  // namespace

void TuneProgressToProto(const TuningProgress& progress, int64_t revision, v1::TuneProgress* out) {
  out->set_phase(PhaseToProto(progress.phase));
  CountersToProto(progress, revision, out);
}

v1::StopReason StopReasonToProto(NonObtuseStop stop) {
  switch (stop) {
    case NonObtuseStop::kNonObtuse:
      return v1::STOP_REASON_NON_OBTUSE;
    case NonObtuseStop::kObtuseLeft:
      return v1::STOP_REASON_OBTUSE_LEFT;
    case NonObtuseStop::kBudgetExhausted:
      return v1::STOP_REASON_BUDGET_EXHAUSTED;
    case NonObtuseStop::kCancelled:
    case NonObtuseStop::kDeadlineExceeded:
      break;
  }
  return v1::STOP_REASON_UNSPECIFIED;
}

void NonObtuseProgressToProto(const NonObtuseProgress& progress, int64_t revision,
                              v1::TuneProgress* out) {
  out->set_phase(v1::TUNE_PHASE_NON_OBTUSE);
  CountersToProto(progress, revision, out);
  v1::NonObtuseProgress* n = out->mutable_non_obtuse();
  n->set_obtuse_count(progress.obtuse_count);
  n->set_max_angle_deg(progress.max_angle_deg);
  n->set_relocations(progress.relocations);
  n->set_ejections(progress.ejections);
  n->set_injections(progress.injections);
  n->set_resamplings(progress.resamplings);
  n->set_passes(progress.passes);
}

namespace {

// What the planar and the surface non-obtuse results share: progress, stop and both qualities.
template <class Result>
v1::NonObtuseProgress* NonObtuseResultCommonToProto(const Result& result, int64_t revision,
                                                    v1::TuneProgress* out) {
  NonObtuseProgressToProto(result.progress, revision, out);
  out->set_stop_reason(StopReasonToProto(result.stop));
  out->set_stop_detail(result.reason);
  v1::NonObtuseProgress* n = out->mutable_non_obtuse();
  MeshQualityToProto(result.initial_quality, n->mutable_initial_quality());
  MeshQualityToProto(result.final_quality, n->mutable_quality());
  return n;
}

}  // namespace

void NonObtuseResultToProto(const NonObtuseResult& result, int64_t revision,
                            v1::TuneProgress* out) {
  v1::NonObtuseProgress* n = NonObtuseResultCommonToProto(result, revision, out);
  for (const ObtuseTriangle& t : result.obtuse_left) {
    for (const Point2& p : t.corner) {
      n->add_obtuse_left_xy(p.x);
      n->add_obtuse_left_xy(p.y);
    }
  }
}

void SurfaceNonObtuseResultToProto(const SurfaceNonObtuseResult& result, int64_t revision,
                                   v1::TuneProgress* out) {
  v1::NonObtuseProgress* n = NonObtuseResultCommonToProto(result, revision, out);
  for (const SurfaceObtuseTriangle& t : result.obtuse_left) {
    for (const Point3& p : t.corner) {
      n->add_obtuse_left_xyz(p.x);
      n->add_obtuse_left_xyz(p.y);
      n->add_obtuse_left_xyz(p.z);
    }
  }
}

}  // namespace disktune

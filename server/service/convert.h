// Proto <-> engine conversions for the API v1 messages, with explicit validation of untrusted
// input before anything reaches the engine. Error messages carry the field path the caller
// passes in ("session.sizing.uniform.radius must be > 0, got -1").
#ifndef DISKTUNE_SERVER_SERVICE_CONVERT_H_
#define DISKTUNE_SERVER_SERVICE_CONVERT_H_

#include <cstddef>
#include <cstdint>
#include <optional>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "disktune/v1/packing.pb.h"
#include "disktune/v1/packing_service.pb.h"
#include "server/engine/analysis/reference_comparison.h"
#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/domain/surface_mesh.h"
#include "server/engine/domain/surface_sizing.h"
#include "server/engine/mesh/mesh_quality.h"
#include "server/engine/nonobtuse/non_obtuse_tuner.h"
#include "server/engine/nonobtuse/surface_non_obtuse_tuner.h"
#include "server/engine/packing/packing_stats.h"
#include "server/engine/packing/surface_packing_verifier.h"
#include "server/engine/tuning/density_tuner.h"

namespace disktune {

// Longest WKT text accepted for a polygon domain.
inline constexpr size_t kMaxWktBytes = size_t{16} << 20;
// Most nodes a grid sizing may have.
inline constexpr int64_t kMaxGridNodes = int64_t{1} << 24;

// INVALID_ARGUMENT with `path` in the message when the kind is missing or a value is out of
// range; the engine's own checks (WKT syntax, self-intersection, ...) come back prefixed by it.
// Planar domains. A valid surface_mesh is UNIMPLEMENTED (no planar Domain holds it: surface
// sessions take SurfaceMeshFromProto); an invalid one INVALID_ARGUMENT as that says.
absl::StatusOr<Domain> DomainFromProto(const v1::Domain& proto, absl::string_view path);

// The validated mesh of a surface domain: INVALID_ARGUMENT with `path` for counts over the caps
// (checked first, from the sizes alone), counts not a multiple of 3, and everything
// SurfaceMesh::Create refuses (which vertex, triangle or edge).
absl::StatusOr<SurfaceMesh> SurfaceMeshFromProto(const v1::SurfaceMesh& proto,
                                                 absl::string_view path);

// An unbound sizing function. On the torus the grid spans the whole square (its extent fields are
// ignored), so `domain` is needed. Binding (and the 1-Lipschitz check over D) is the caller's.
absl::StatusOr<SizingFunction> SizingFromProto(const v1::Sizing& proto, const Domain& domain,
                                               absl::string_view path);

// The radius of a surface session: uniform sizing, finite, in [kMinLength, kMaxLength]
// (INVALID_ARGUMENT otherwise); the other kinds are UNIMPLEMENTED on surfaces for now.
absl::StatusOr<double> SurfaceRadiusFromProto(const v1::Sizing& proto, absl::string_view path);

// The sizing of a surface session: uniform (as SurfaceRadiusFromProto), or per_vertex (issue 13):
// the radii count must equal the mesh's vertex count (checked first), then SurfaceSizing::Create
// (finite, in [kMinLength, kMaxLength], 1-Lipschitz on every triangle), its errors
// INVALID_ARGUMENT prefixed with `path`.per_vertex.radii.
struct SurfaceSessionSizing {
  double radius = 0;                        // uniform; with per_vertex, the smallest vertex radius
  std::optional<SurfaceSizing> per_vertex;  // set for per_vertex sizing
};
absl::StatusOr<SurfaceSessionSizing> SurfaceSizingFromProto(const v1::Sizing& proto,
                                                            const SurfaceMesh& mesh,
                                                            absl::string_view path);

// As StatsToProto, with the largest gap's 3D point (max_gap_x, _y, _z).
void SurfaceStatsToProto(const SurfacePackingStats& stats, int64_t revision, double verify_seconds,
                         v1::PackingStats* out);

// Longest max_seconds a Tune accepts: a year.
inline constexpr double kMaxTuneSeconds = 365.0 * 24 * 3600;

// The tuner's options for a Tune request (all but the seed, which the service derives from the
// session). INVALID_ARGUMENT for a target that is not finite or outside
// [kSparsestDensity, kDensestDensity], a phase outside the enum, negative
// budgets, or max_seconds not finite or over kMaxTuneSeconds.
absl::StatusOr<TuningOptions> TuningOptionsFromProto(const v1::TuneRequest& request);
// Whether a Tune request asks for non-obtuse tuning (TUNE_OBJECTIVE_NON_OBTUSE); INVALID_ARGUMENT
// for an objective outside the enum.
absl::StatusOr<bool> NonObtuseObjective(const v1::TuneRequest& request);
// The non-obtuse tuner's options for a Tune request with TUNE_OBJECTIVE_NON_OBTUSE (all but the
// seed): INVALID_ARGUMENT for a target_density or a phase given, or budgets as above.
absl::StatusOr<NonObtuseOptions> NonObtuseOptionsFromProto(const v1::TuneRequest& request);

void StatsToProto(const PackingStats& stats, int64_t revision, double verify_seconds,
                  v1::PackingStats* out);

void HistogramToProto(const Histogram& histogram, v1::Histogram* out);

void MeshQualityToProto(const MeshQuality& quality, v1::MeshQuality* out);

void ReferenceComparisonToProto(const ReferenceComparison& comparison,
                                v1::ReferenceComparison* out);

// INVALID_ARGUMENT for TUNE_PHASE_UNSPECIFIED (the caller's "automatic") or a value outside the
// enum.
absl::StatusOr<TuningPhase> PhaseFromProto(v1::TunePhase phase);
v1::TunePhase PhaseToProto(TuningPhase phase);
// UNSPECIFIED for the stops that end a call with a status (cancelled, deadline).
v1::StopReason StopReasonToProto(TuningStop stop);

// A Tune's progress at `revision` (its stats and stop reason are the caller's).
void TuneProgressToProto(const TuningProgress& progress, int64_t revision, v1::TuneProgress* out);

// The same for non-obtuse tuning, and the final message's stop reason, detail, mesh figures and
// the triangles left.
v1::StopReason StopReasonToProto(NonObtuseStop stop);
void NonObtuseProgressToProto(const NonObtuseProgress& progress, int64_t revision,
                              v1::TuneProgress* out);
void NonObtuseResultToProto(const NonObtuseResult& result, int64_t revision, v1::TuneProgress* out);
// The same for a surface session: the obtuse triangles left in obtuse_left_xyz.
void SurfaceNonObtuseResultToProto(const SurfaceNonObtuseResult& result, int64_t revision,
                                   v1::TuneProgress* out);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_CONVERT_H_

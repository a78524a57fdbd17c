#include "server/service/session_recovery.h"

#include <chrono>
#include <optional>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "disktune/v1/packing.pb.h"
#include "server/engine/base/status_macros.h"
#include "server/engine/packing/packing_verifier.h"
#include "server/engine/packing/surface_packing_verifier.h"
#include "server/service/convert.h"
#include "server/service/stored_records.h"

namespace disktune {
namespace {

// The stored `record` applied to `packing`; `what` names it in the error.
absl::Status Apply(const StoredRecord& record, absl::string_view what, Packing& packing) {
  absl::StatusOr<PackingChanges> changes = DecodePackingChanges(record.bytes);
  if (!changes.ok())
    return absl::DataLossError(absl::StrCat(what, ": ", changes.status().message()));
  if (absl::Status applied = packing.ApplyChanges(*changes); !applied.ok()) {
    return absl::DataLossError(
        absl::StrCat(what, " does not fit the packing before it: ", applied.message()));
  }
  return absl::OkStatus();
}

absl::Status CheckDigest(const Packing& packing, const StoredRecord& record,
                         absl::string_view what) {
  if (PackingDigest(packing) != record.digest) {
    return absl::DataLossError(absl::StrCat(what,
                                            ": the rebuilt packing's digest differs from the "
                                            "stored one"));
  }
  return absl::OkStatus();
}

struct Rebuilt {
  Packing packing;
  std::vector<Point2> initial_centers;
  int64_t revision = 1;
  int64_t log_bytes = 0;
  uint64_t digest = 0;
};

absl::StatusOr<Rebuilt> Rebuild(const StoredSession& stored) {
  v1::Session spec;
  if (!spec.ParseFromString(stored.spec)) {
    return absl::DataLossError("its request (domain, sizing, seed) could not be decoded");
  }
  absl::StatusOr<Domain> domain = DomainFromProto(spec.domain(), "domain");
  if (!domain.ok())
    return absl::DataLossError(absl::StrCat("its domain: ", domain.status().message()));
  absl::StatusOr<SizingFunction> sizing = SizingFromProto(spec.sizing(), *domain, "sizing");
  absl::StatusOr<SizingFunction> bound =
      sizing.ok() ? sizing->BindTo(*domain) : absl::StatusOr<SizingFunction>(sizing.status());
  if (!bound.ok())
    return absl::DataLossError(absl::StrCat("its sizing: ", bound.status().message()));

  Packing packing(*domain, *bound);
  RETURN_IF_ERROR(Apply(stored.initial, "its initial points", packing));
  RETURN_IF_ERROR(CheckDigest(packing, stored.initial, "its initial points"));
  Rebuilt rebuilt{std::move(packing), {}, 1, 0, stored.initial.digest};
  rebuilt.initial_centers = rebuilt.packing.centers();
  if (stored.checkpoint.has_value()) {
    const StoredRecord& checkpoint = *stored.checkpoint;
    const std::string what = absl::StrCat("its checkpoint at revision ", checkpoint.revision);
    rebuilt.packing = Packing(*domain, *bound);
    RETURN_IF_ERROR(Apply(checkpoint, what, rebuilt.packing));
    RETURN_IF_ERROR(CheckDigest(rebuilt.packing, checkpoint, what));
    rebuilt.revision = checkpoint.revision;
    rebuilt.digest = checkpoint.digest;
  }
  for (const StoredRecord& record : stored.revisions) {
    if (record.revision <= rebuilt.revision) continue;  // before the checkpoint
    if (record.revision != rebuilt.revision + 1) {
      return absl::DataLossError(absl::StrCat("its change log of revision ", rebuilt.revision + 1,
                                              " is missing (the next stored is ", record.revision,
                                              ")"));
    }
    RETURN_IF_ERROR(Apply(record, absl::StrCat("its change log of revision ", record.revision),
                          rebuilt.packing));
    rebuilt.revision = record.revision;
    rebuilt.digest = record.digest;
    rebuilt.log_bytes += static_cast<int64_t>(record.bytes.size());
  }
  // Once at the end: the digest of every slot, bit for bit.
  if (PackingDigest(rebuilt.packing) != rebuilt.digest) {
    return absl::DataLossError(absl::StrCat("its packing rebuilt at revision ", rebuilt.revision,
                                            " differs from the stored digest"));
  }
  return rebuilt;
}

// A surface session (issue 13): its mesh from the spec, its packing whole from its last record
// (surface records are whole packings, never change logs: the initial one, a checkpoint or a
// revision), checked against the stored digest and the spec's radius, then verified on the mesh.
// `initial_centres` gets the centres of the initial record (checked against its digest too), the
// session's reference state.
absl::StatusOr<std::shared_ptr<const SurfaceSession>> RebuildSurface(
    const StoredSession& stored, const v1::Session& spec, const RunControl& control,
    int64_t* revision, std::vector<Point3>* initial_centres) {
  absl::StatusOr<SurfaceMesh> mesh =
      SurfaceMeshFromProto(spec.domain().surface_mesh(), "domain.surface_mesh");
  if (!mesh.ok()) return absl::DataLossError(absl::StrCat("its mesh: ", mesh.status().message()));
  absl::StatusOr<SurfaceSessionSizing> sizing =
      SurfaceSizingFromProto(spec.sizing(), *mesh, "sizing");
  if (!sizing.ok())
    return absl::DataLossError(absl::StrCat("its sizing: ", sizing.status().message()));
  // Every surface record is a whole packing: the state is the last of the initial one, the
  // checkpoint and the revisions after it (each of which must follow the one before).
  const StoredRecord* last = stored.checkpoint.has_value() ? &*stored.checkpoint : &stored.initial;
  for (const StoredRecord& log : stored.revisions) {
    if (log.revision <= last->revision) continue;  // before the checkpoint
    if (log.revision != last->revision + 1) {
      return absl::DataLossError(absl::StrCat("its revision ", last->revision + 1,
                                              " is missing (the next stored is ", log.revision,
                                              ")"));
    }
    last = &log;
  }
  const StoredRecord& record = *last;
  const std::string what = &record == &stored.initial
                               ? std::string("its initial points")
                               : absl::StrCat("its surface packing at revision ", record.revision);
  absl::StatusOr<SurfacePacking> packing = DecodeSurfacePacking(record.bytes);
  if (!packing.ok())
    return absl::DataLossError(absl::StrCat(what, ": ", packing.status().message()));
  if (SurfacePackingDigest(*packing) != record.digest) {
    return absl::DataLossError(
        absl::StrCat(what, ": the rebuilt packing's digest differs from the stored one"));
  }
  if (!sizing->per_vertex.has_value()) {
    if (packing->variable()) {
      return absl::DataLossError(
          absl::StrCat(what, ": a radius per centre where its request's sizing is uniform"));
    }
    if (packing->radius != sizing->radius) {
      return absl::DataLossError(absl::StrFormat("%s: radius %.17g, its request's is %.17g", what,
                                                 packing->radius, sizing->radius));
    }
  } else {
    // Variable sizing: every radius the sizing's at its centre, bit for bit.
    if (!packing->variable()) {
      return absl::DataLossError(
          absl::StrCat(what, ": one radius where its request's sizing is per vertex"));
    }
    for (size_t i = 0; i < packing->centres.size(); ++i) {
      const int32_t t = packing->triangles[i];
      if (t < 0 || t >= mesh->triangle_count()) break;  // the verifier names it below
      const double expected = sizing->per_vertex->RadiusAt(t, packing->centres[i]);
      if (packing->radii[i] != expected) {
        return absl::DataLossError(absl::StrFormat(
            "%s: centre %d has radius %.17g, its request's sizing gives %.17g there", what, i,
            packing->radii[i], expected));
      }
    }
  }
  if (&record == &stored.initial) {
    *initial_centres = packing->centres;
  } else {
    absl::StatusOr<SurfacePacking> initial = DecodeSurfacePacking(stored.initial.bytes);
    if (!initial.ok()) {
      return absl::DataLossError(absl::StrCat("its initial points: ", initial.status().message()));
    }
    if (SurfacePackingDigest(*initial) != stored.initial.digest) {
      return absl::DataLossError(
          "its initial points: the rebuilt packing's digest differs from the stored one");
    }
    *initial_centres = std::move(initial->centres);
  }
  const auto verify_start = std::chrono::steady_clock::now();
  absl::StatusOr<SurfacePackingStats> stats = VerifySurfacePacking(*mesh, *packing, control);
  if (!stats.ok()) {
    if (absl::IsInvalidArgument(stats.status())) {
      return absl::DataLossError(absl::StrCat(what, ": ", stats.status().message()));
    }
    return stats.status();
  }
  if (!stats->stats.conflict_free || !stats->stats.maximal) {
    return absl::DataLossError(absl::StrFormat(
        "its surface packing at revision %d fails verification (conflict_free = %s, maximal = %s, "
        "min_distance_ratio = %.17g, max_gap_ratio = %.17g)",
        record.revision, stats->stats.conflict_free ? "true" : "false",
        stats->stats.maximal ? "true" : "false", stats->stats.min_distance_ratio,
        stats->stats.max_gap_ratio));
  }
  const double verify_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - verify_start).count();
  *revision = record.revision;
  return std::make_shared<const SurfaceSession>(
      SurfaceSession{*std::move(mesh), *std::move(packing), *stats, verify_seconds});
}

}  // namespace

RecoveredSession RecoverSession(const StoredSession& stored, const RunControl& control) {
  const auto start = std::chrono::steady_clock::now();
  const auto seconds = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  RecoveredSession out;
  out.revision = stored.checkpoint.has_value() ? stored.checkpoint->revision : 1;
  if (!stored.revisions.empty())
    out.revision = std::max(out.revision, stored.revisions.back().revision);
  const auto damaged = [&](const absl::Status& status) {
    out.entry = std::make_shared<SessionEntry>(stored.tenant, stored.spec, PlaceholderPacking());
    out.entry->set_damage(std::string(status.message()));
    out.entry->set_revision(out.revision);
    out.seconds = seconds();
    return out;
  };
  if (v1::Session spec; spec.ParseFromString(stored.spec) && spec.domain().has_surface_mesh()) {
    int64_t revision = 1;
    std::vector<Point3> initial_centres;
    absl::StatusOr<std::shared_ptr<const SurfaceSession>> surface =
        RebuildSurface(stored, spec, control, &revision, &initial_centres);
    if (!surface.ok()) return damaged(surface.status());
    out.revision = revision;
    out.entry = std::make_shared<SessionEntry>(stored.tenant, stored.spec, PlaceholderPacking());
    out.entry->set_surface(*std::move(surface));
    out.entry->set_surface_initial_centres(std::move(initial_centres));
    out.entry->set_revision(revision);
    out.entry->set_tunes_started(stored.tunes_started);
    out.entry->journal() = SessionJournal(SurfacePackingDigest(out.entry->surface()->packing), 0);
    out.seconds = seconds();
    return out;
  }
  absl::StatusOr<Rebuilt> rebuilt = Rebuild(stored);
  if (!rebuilt.ok()) return damaged(rebuilt.status());
  const auto verify_start = std::chrono::steady_clock::now();
  absl::StatusOr<PackingStats> stats = VerifyPacking(rebuilt->packing, control);
  if (!stats.ok()) return damaged(stats.status());
  if (!stats->conflict_free || !stats->maximal) {
    return damaged(absl::DataLossError(absl::StrFormat(
        "its packing at revision %d fails verification (conflict_free = %s, maximal = %s, "
        "min_distance_ratio = %.17g, max_gap_ratio = %.17g)",
        rebuilt->revision, stats->conflict_free ? "true" : "false",
        stats->maximal ? "true" : "false", stats->min_distance_ratio, stats->max_gap_ratio)));
  }
  const double verify_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - verify_start).count();
  out.revision = rebuilt->revision;
  out.entry = std::make_shared<SessionEntry>(
      stored.tenant, stored.spec, std::move(rebuilt->packing), std::move(rebuilt->initial_centers));
  out.entry->set_revision(rebuilt->revision);
  out.entry->set_tunes_started(stored.tunes_started);
  out.entry->journal() = SessionJournal(rebuilt->digest, rebuilt->log_bytes);
  out.entry->verification().Put({rebuilt->revision, *stats, verify_seconds});
  out.seconds = seconds();
  return out;
}

}  // namespace disktune

#include "server/service/packing_service_impl.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <random>
#include <shared_mutex>
#include <thread>
#include <utility>
#include <vector>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "google/protobuf/util/time_util.h"
#include "grpcpp/health_check_service_interface.h"
#include "server/engine/analysis/fibre_descriptors.h"
#include "server/engine/analysis/radial_distribution.h"
#include "server/engine/analysis/reference_comparison.h"
#include "server/engine/analysis/spectral_analysis.h"
#include "server/engine/analysis/surface_analysis.h"
#include "server/engine/base/random.h"
#include "server/engine/base/run_control.h"
#include "server/engine/base/status_macros.h"
#include "server/engine/mesh/delaunay_mesh.h"
#include "server/engine/mesh/mesh_quality.h"
#include "server/engine/mesh/restricted_delaunay_mesh.h"
#include "server/engine/nonobtuse/surface_density_tuner.h"
#include "server/engine/nonobtuse/surface_non_obtuse_tuner.h"
#include "server/engine/packing/packing_verifier.h"
#include "server/engine/sampling/boundary_sampling.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"
#include "server/engine/sampling/peak_memory.h"
#include "server/engine/sampling/surface_mps.h"
#include "server/engine/tuning/density_tuner.h"
#include "server/engine/tuning/tuning_phase.h"
#include "server/service/call_control.h"
#include "server/service/convert.h"
#include "server/service/fibre_convert.h"
#include "server/service/handler_guard.h"
#include "server/service/session_lease.h"
#include "server/service/session_recovery.h"
#include "server/service/status_util.h"
#include "server/service/tune_driver.h"

namespace disktune {
namespace {

constexpr absl::string_view kNamePrefix = "sessions/";
constexpr int kDefaultPageSize = 50;
constexpr int kMaxPageSize = 1000;
// Sampler grid cells allowed per disk of the cap: uniform sizing needs about 2.9 a disk on the
// torus, more on polygons that fill little of their bounding box.
constexpr double kGridCellsPerDisk = 16;

// Verified figures of the entry's current revision or a later one; the caller must not hold the
// entry's lock. The verification is shared with the session's other readers, and runs on a
// snapshot: a Tune waiting for its exclusive lock is held up by the copy, not the verification.
//
// A reader's verification yields to a Tune of the session (see SharedVerification::AtLeast) and
// reserves its snapshot and triangulation in `budget`; the Tune's own final one does neither (its
// reservation covers it): `budget` is then null.
absl::StatusOr<CachedStats> StatsOf(grpc::ServerContext* context, const std::atomic<bool>* aborting,
                                    const SessionEntry& entry, MemoryBudget* budget,
                                    const Tenant* tenant = nullptr) {
  if (entry.is_surface()) {
    // Each revision's figures are verified before it is set (at its create or by its Tune).
    const auto [surface, revision] = entry.SurfaceSnapshot();
    return CachedStats{revision, surface->stats.stats, surface->verify_seconds};
  }
  int64_t revision = 0;
  {
    const std::shared_lock<SessionMutex> lock(entry.mutex());
    revision = entry.revision();
  }
  if (std::optional<CachedStats> cached = entry.verification().Cached(revision)) return *cached;
  const CallControl call(context, aborting);
  const auto verify = [&]() -> absl::StatusOr<CachedStats> {
    std::optional<Packing> snapshot;
    int64_t snapshot_revision = 0;
    MemoryBudget::Reservation memory;
    {
      const std::shared_lock<SessionMutex> lock(entry.mutex());
      const Packing& packing = entry.packing();
      if (budget != nullptr) {
        ASSIGN_OR_RETURN(
            memory, budget->Reserve(PackingBytes(packing) +
                                        EstimateVerifyPeakBytes(static_cast<double>(packing.size()),
                                                                packing.sizing().uniform()),
                                    "a verification of a session's current revision", tenant));
      }
      snapshot.emplace(packing);
      snapshot_revision = entry.revision();
    }
    const auto start = SteadyClock::now();
    absl::StatusOr<PackingStats> stats = VerifyPacking(*snapshot, call.control());
    if (!stats.ok()) return call.Explain(stats.status());
    return CachedStats{snapshot_revision, *stats, SecondsSince(start)};
  };
  const auto stop = [&]() -> absl::Status {
    if (call.control().ShouldStop()) return call.Explain(call.control().StopStatus());
    return absl::OkStatus();
  };
  return entry.verification().AtLeast(revision, verify, stop, budget != nullptr && entry.tuning());
}

// INTERNAL for a sampled packing that failed verification: every stored session must be a
// maximal, conflict-free packing, so anything else is a sampler bug, reported rather than served.
absl::Status UnverifiedPackingError(absl::string_view sampler, const PackingStats& stats,
                                    uint64_t seed) {
  return absl::InternalError(absl::StrFormat(
      "the %s produced a packing that failed verification (conflict_free = %s, maximal = %s, "
      "min_distance_ratio = %.17g, max_gap_ratio = %.17g, seed = %d); nothing was stored; please "
      "report this with the request",
      sampler, stats.conflict_free ? "true" : "false", stats.maximal ? "true" : "false",
      stats.min_distance_ratio, stats.max_gap_ratio, seed));
}

// g(r) into `response`: without an asked rdf_max_distance, a FAILED_PRECONDITION (the default
// reach does not fit the domain) is a reason in the response, not the call's error.
absl::Status SetRadialDistribution(const absl::StatusOr<RadialDistribution>& rdf, double rdf_max,
                                   const CallControl& call, v1::Analysis* response) {
  if (!rdf.ok()) {
    if (!absl::IsFailedPrecondition(rdf.status()) || rdf_max > 0) {
      return call.Explain(rdf.status());
    }
    response->set_rdf_unavailable_reason(
        absl::StrCat("g(r): ", rdf.status().message(), " (rdf_max_distance)"));
    return absl::OkStatus();
  }
  response->mutable_rdf_distance()->Add(rdf->distance.begin(), rdf->distance.end());
  response->mutable_rdf_value()->Add(rdf->value.begin(), rdf->value.end());
  response->set_rdf_hex_spacing(rdf->hex_spacing);
  response->set_rdf_reference_count(rdf->reference_count);
  return absl::OkStatus();
}

// Releases a session's tuning claim when the Tune call ends, however it ends.
class TuningClaim {
 public:
  explicit TuningClaim(SessionEntry* entry) : entry_(entry) {}
  TuningClaim(const TuningClaim&) = delete;
  TuningClaim& operator=(const TuningClaim&) = delete;
  ~TuningClaim() { entry_->EndTuning(); }

 private:
  SessionEntry* const entry_;
};

uint64_t RandomSeed() {
  std::random_device device;
  return (uint64_t{device()} << 32) ^ device();
}

}  // namespace

absl::StatusOr<std::string> ParseSessionName(absl::string_view name, absl::string_view field) {
  if (name.substr(0, kNamePrefix.size()) == kNamePrefix) {
    const absl::string_view id = name.substr(kNamePrefix.size());
    if (SessionStore::IsWellFormedId(id)) return std::string(id);
  }
  return absl::InvalidArgumentError(absl::StrCat(
      field, " must be \"sessions/{id}\" with id matching [a-z0-9][a-z0-9-]{0,62}, got \"",
      EscapeForMessage(name, 100), "\""));
}

absl::StatusOr<int> PeriodogramMaxFrequency(int64_t disk_count, int requested) {
  if (requested < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_frequency must be >= 0 (0 means ceil(2.5 sqrt(N))), got ", requested));
  }
  const auto work = [disk_count](int m) {
    return static_cast<double>(disk_count) * (m + 1.0) * (2.0 * m + 1.0);
  };
  if (requested == 0) {
    int m =
        std::clamp(static_cast<int>(std::ceil(2.5 * std::sqrt(static_cast<double>(disk_count)))), 1,
                   kMaxAnalyzeFrequency);
    while (m > 1 && work(m) > kMaxPeriodogramWork) --m;
    return m;
  }
  const int m = std::min(requested, kMaxAnalyzeFrequency);
  if (work(m) > kMaxPeriodogramWork) {
    int fit = m;
    while (fit > 1 && work(fit) > kMaxPeriodogramWork) --fit;
    return absl::ResourceExhaustedError(absl::StrFormat(
        "max_frequency %d over %d disks needs %.3g operations, over this server's budget of "
        "%.3g; ask for max_frequency <= %d or 0 for the largest that fits",
        m, disk_count, work(m), kMaxPeriodogramWork, fit));
  }
  return m;
}

absl::Status SpectrumImageFits(int max_frequency, int max_message_bytes) {
  // 4 bytes a float, room for the rest of the Analysis (a few 10 kB) and framing.
  const auto bytes = [](int m) { return 4.0 * (2.0 * m + 1) * (2.0 * m + 1) + (1 << 20); };
  if (bytes(max_frequency) <= max_message_bytes) return absl::OkStatus();
  int fit = max_frequency;
  while (fit > 1 && bytes(fit) > max_message_bytes) --fit;
  return absl::ResourceExhaustedError(absl::StrFormat(
      "the spectrum image at max_frequency %d is %.3g bytes, over this server's message limit of "
      "%d bytes; ask for max_frequency <= %d with include_spectrum_image, or leave the image out",
      max_frequency, bytes(max_frequency), max_message_bytes, fit));
}

PackingServiceImpl::PackingServiceImpl(const ServerOptions& options,
                                       std::shared_ptr<const Authenticator> authenticator,
                                       std::unique_ptr<DurableStore> durable)
    : options_(options),
      authenticator_(authenticator != nullptr
                         ? std::move(authenticator)
                         : std::make_shared<const Authenticator>(options.tenant_quota)),
      budget_(options.max_memory_bytes),
      store_(options.max_sessions),
      durable_(durable != nullptr ? std::move(durable) : std::make_unique<VolatileStore>()) {
  if (options.tune_threads > 0) {
    tune_turns_ = std::make_unique<std::counting_semaphore<1024>>(options.tune_threads);
  }
}

absl::Status PackingServiceImpl::RestoreSessions(std::ostream& log) {
  if (durable_->shared()) {
    // Replicas share the store: each loads the sessions it is asked for, under a lease.
    log << "disktuned: sessions in " << durable_->Describe()
        << " are loaded when asked for, one replica at a time" << std::endl;
    return absl::OkStatus();
  }
  int restored = 0, damaged = 0;
  RETURN_IF_ERROR(durable_->ForEachSession([&](StoredSession stored) -> absl::Status {
    const RecoveredSession recovered = RecoverSession(stored, RunControl());
    // The tenant is named in the log (an operator's view), never to other tenants.
    const std::string name =
        absl::StrCat(kNamePrefix, stored.id,
                     stored.tenant.empty() ? "" : absl::StrCat(" of tenant ", stored.tenant));
    const SessionEntry& entry = *recovered.entry;
    if (entry.damage().empty()) {
      ++restored;
      log << "disktuned: restored " << name << " at revision " << recovered.revision << " ("
          << (entry.surface() != nullptr
                  ? absl::StrCat(entry.surface()->packing.centres.size(), " disks on a surface")
                  : absl::StrCat(entry.packing().size(), " disks"))
          << ", rebuilt and verified in " << absl::StrFormat("%.3f", recovered.seconds) << " s)\n";
    } else {
      ++damaged;
      log << "disktuned: DAMAGED " << name << " (stored up to revision " << recovered.revision
          << "): " << entry.damage() << "; it is not served (DATA_LOSS) until deleted\n";
    }
    // What it holds is counted against the budget and its tenant's share, even over them:
    // refusing would not free it.
    recovered.entry->set_memory(budget_.Hold(entry.MemoryBytes(), stored.tenant));
    return store_.Restore(stored.tenant, stored.id, recovered.entry);
  }));
  log << "disktuned: sessions in " << durable_->Describe() << ": " << restored << " restored"
      << (damaged > 0 ? absl::StrCat(", ", damaged, " DAMAGED") : "") << std::endl;
  if (store_.size() > options_.max_sessions) {
    log << "disktuned: " << store_.size() << " sessions are stored, over --max-sessions "
        << options_.max_sessions << "; creates are refused until some are deleted" << std::endl;
  }
  return absl::OkStatus();
}

grpc::Status PackingServiceImpl::Serve(const grpc::ServerContext& context,
                                       absl::FunctionRef<absl::Status(const Tenant&)> body) const {
  return ToGrpcStatus(Guarded([&]() -> absl::Status {
    // Held for the call: a reload (SIGHUP) that drops the token does not stop a call begun.
    ASSIGN_OR_RETURN(const std::shared_ptr<const Tenant> tenant,
                     authenticator_->Authenticate(context.client_metadata()));
    return body(*tenant);
  }));
}

absl::StatusOr<std::shared_ptr<SessionEntry>> PackingServiceImpl::Lookup(const Tenant& tenant,
                                                                         absl::string_view name,
                                                                         std::string* id,
                                                                         bool allow_damaged) const {
  ASSIGN_OR_RETURN(std::string parsed, ParseSessionName(name, "name"));
  ASSIGN_OR_RETURN(std::shared_ptr<SessionEntry> entry,
                   AcquireSession(store_, *durable_, budget_, tenant.name, parsed));
  if (!allow_damaged && !entry->damage().empty()) {
    return absl::DataLossError(absl::StrCat("session \"", kNamePrefix, parsed,
                                            "\" could not be restored from the server's store at "
                                            "its start (",
                                            entry->damage(),
                                            "); it is not served; delete it and create it again"));
  }
  if (id != nullptr) *id = std::move(parsed);
  return entry;
}

absl::Status PackingServiceImpl::FillSession(grpc::ServerContext* context, const Tenant& tenant,
                                             absl::string_view id, const SessionEntry& entry,
                                             v1::Session* out) const {
  if (!entry.damage().empty()) {
    // Whatever of its request could be read, and why it is not served.
    if (!out->ParseFromString(entry.spec())) out->Clear();
    out->set_name(absl::StrCat(kNamePrefix, id));
    out->set_revision(entry.revision());
    out->set_storage_state(v1::STORAGE_STATE_DAMAGED);
    out->set_storage_error(entry.damage());
    return absl::OkStatus();
  }
  if (!out->ParseFromString(entry.spec())) {
    return absl::InternalError("a stored session could not be decoded");
  }
  out->set_name(absl::StrCat(kNamePrefix, id));
  out->set_storage_state(durable_->durable() ? v1::STORAGE_STATE_STORED : v1::STORAGE_STATE_MEMORY);
  if (entry.is_surface()) {
    const auto [surface, revision] = entry.SurfaceSnapshot();
    out->set_revision(revision);
    SurfaceStatsToProto(surface->stats, revision, surface->verify_seconds, out->mutable_stats());
    return absl::OkStatus();
  }
  ASSIGN_OR_RETURN(const CachedStats stats, StatsOf(context, &aborting_, entry, &budget_, &tenant));
  out->set_revision(stats.revision);
  {
    const std::shared_lock<SessionMutex> lock(entry.mutex());
    out->set_pinned_disk_count(entry.packing().pinned_count());
  }
  StatsToProto(stats.stats, stats.revision, stats.verify_seconds, out->mutable_stats());
  out->mutable_stats()->set_fibre_volume_fraction(
      FibreVolumeFractionOf(*out, stats.stats.disk_count));
  return absl::OkStatus();
}

absl::Status PackingServiceImpl::DoCreateSession(grpc::ServerContext* context, const Tenant& tenant,
                                                 const v1::CreateSessionRequest& request,
                                                 v1::Session* response) {
  if (!request.has_session()) {
    return absl::InvalidArgumentError("session is required: give its domain and sizing");
  }
  const v1::Session& session = request.session();
  // Cheap refusals first, so a full store or taken id costs no sampling. The slot counts this
  // create against max_sessions until it is stored or fails.
  ASSIGN_OR_RETURN(SessionStore::CreateSlot slot, store_.StartCreate(tenant, request.session_id()));
  if (session.domain().has_surface_mesh()) {
    return DoCreateSurfaceSession(context, tenant, session, std::move(slot), response);
  }
  ASSIGN_OR_RETURN(Domain domain, DomainFromProto(session.domain(), "session.domain"));
  // A fibre session may leave its sizing to the server (r = 2 R + g).
  ASSIGN_OR_RETURN(const v1::Sizing sizing_proto, CreateSizing(session));
  ASSIGN_OR_RETURN(const SizingFunction sizing,
                   SizingFromProto(sizing_proto, domain, "session.sizing"));
  absl::StatusOr<SizingFunction> bound = sizing.BindTo(domain);
  if (!bound.ok()) {
    return absl::Status(bound.status().code(),
                        absl::StrCat("session.sizing: ", bound.status().message()));
  }
  // A conforming session adds its pinned boundary disks (an upper bound: thin, long boundaries
  // can hold more of them than the area suggests).
  const double estimate =
      EstimateMpsDiskCount(domain, *bound) + (session.boundary_conforming() && !domain.periodic()
                                                  ? EstimateBoundaryDiskCount(domain, *bound)
                                                  : 0.0);
  if (!(estimate <= static_cast<double>(options_.max_disks_per_session))) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "the packing would hold about %.0f disks, over this server's cap of %d; use a larger "
        "radius or a smaller domain",
        estimate, options_.max_disks_per_session));
  }
  RETURN_IF_ERROR(store_.ClaimDisks(slot, tenant, estimate));
  // The sampler's time and memory follow its base grid, cells of side r_min / sqrt(2) over the
  // bounding box, not the disk count: a variable sizing with a tiny r_min yields few disks but a
  // huge grid (e.g. r from 1e-4 to 0.1 on the unit torus: 2e8 cells, 1.6 GB, for ~2000 disks).
  // The engine caps the grid at 2^28 cells; the server holds it to its own budget.
  const Box2& box = domain.bounding_box();
  const double cells = EstimateMpsGridCells(domain, *bound);
  const double max_cells = kGridCellsPerDisk * static_cast<double>(options_.max_disks_per_session);
  if (!(cells <= max_cells)) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "session.sizing: the smallest radius %.17g is too small for this domain (%.9g x %.9g): "
        "sampling would need a grid of %.0f cells, over this server's budget of %.0f; raise the "
        "smallest radius (r_min or the smallest grid value)",
        bound->min_radius(), box.width(), box.height(), cells, max_cells));
  }
  // On a jagged polygon the time follows the boundary's edge visits, not the disks (issue 9).
  const double boundary_work =
      EstimateMpsBoundaryWork(domain, *bound) +
      (session.boundary_conforming() ? EstimateBoundarySamplingWork(domain, *bound) : 0.0);
  if (!(boundary_work <= static_cast<double>(options_.max_boundary_work_per_session))) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "session.domain: sampling this boundary (%d edges) at the smallest radius %.17g would "
        "cost about %.0f edge visits, over this server's budget of %d; use a larger radius or a "
        "boundary with fewer or shorter edges",
        domain.boundary().size(), bound->min_radius(), boundary_work,
        options_.max_boundary_work_per_session));
  }
  const uint64_t seed = session.has_seed() ? session.seed() : RandomSeed();
  if (session.boundary_conforming() && domain.periodic()) {
    return absl::InvalidArgumentError(
        "session.boundary_conforming needs a polygon domain (session.domain.wkt): the torus has "
        "no boundary to conform to; unset it for torus sessions");
  }
  const double max_subsegment = session.boundary_max_subsegment();
  if (max_subsegment != 0 && !session.boundary_conforming()) {
    return absl::InvalidArgumentError(
        "session.boundary_max_subsegment needs session.boundary_conforming (it shapes the pinned "
        "boundary disks); set both or neither");
  }
  if (max_subsegment != 0 &&
      !(max_subsegment >= kMinMaxSubsegmentRadii && max_subsegment <= kMaxMaxSubsegmentRadii)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "session.boundary_max_subsegment must be 0 (unset) or in [%g, %g] radii, not %.17g "
        "(about 1.414 for non-obtuse meshes)",
        kMinMaxSubsegmentRadii, kMaxMaxSubsegmentRadii, max_subsegment));
  }

  // Reserved before the sampler allocates; what the session goes on holding is kept below.
  ASSIGN_OR_RETURN(
      MemoryBudget::Reservation memory,
      budget_.Reserve(EstimateCreatePeakBytes(domain, *bound, session.boundary_conforming()),
                      absl::StrFormat("a create of about %.0f disks", estimate), &tenant));

  const CallControl call(context, &aborting_);
  const auto start = SteadyClock::now();
  absl::StatusOr<Packing> sampled =
      session.boundary_conforming()
          ? SampleBoundaryConformingPacking(domain, *bound, seed, call.control(), {},
                                            {.max_subsegment_radii = max_subsegment})
          : SampleMaximalPoissonDisks(domain, *bound, seed, call.control());
  if (!sampled.ok()) return call.Explain(sampled.status());
  Packing packing = *std::move(sampled);
  const int64_t pinned_count = packing.pinned_count();
  const double generate_seconds = SecondsSince(start);
  const auto verify_start = SteadyClock::now();
  absl::StatusOr<PackingStats> verified = VerifyPacking(packing, call.control());
  // The verifier's triangulation is several times the packing's size and glibc keeps freed
  // memory mapped; hand it back once per create so RSS tracks the sessions actually held.
  ReleaseFreedMemory();
  if (!verified.ok()) return call.Explain(verified.status());
  const PackingStats& stats = *verified;
  if (!stats.conflict_free || !stats.maximal) return UnverifiedPackingError("sampler", stats, seed);
  const CachedStats cached{1, stats, SecondsSince(verify_start)};

  // The resource's immutable fields, kept as bytes so the store stays protobuf-free.
  v1::Session spec;
  *spec.mutable_domain() = session.domain();
  *spec.mutable_sizing() = sizing_proto;
  if (session.has_fibre()) *spec.mutable_fibre() = session.fibre();
  spec.set_seed(seed);
  spec.set_boundary_conforming(session.boundary_conforming());
  spec.set_boundary_max_subsegment(max_subsegment);
  *spec.mutable_create_time() = google::protobuf::util::TimeUtil::GetCurrentTime();
  spec.set_generate_seconds(generate_seconds);
  // A caller that gave up during verification gets CANCELLED / DEADLINE_EXCEEDED and must not
  // find a session it was told failed.
  if (context->IsCancelled()) return absl::CancelledError("the call was cancelled");
  if (call.control().ShouldStop()) return call.Explain(call.control().StopStatus());
  auto entry =
      std::make_shared<SessionEntry>(tenant.name, spec.SerializeAsString(), std::move(packing));
  entry->verification().Put(cached);
  // Stored (all or nothing), under its tenant, before anyone can see it, and while the create's
  // peak is still reserved: the record (about 20 bytes a disk) and SQLite's copy of it count
  // against the budget. A kill from here on leaves a whole session that the caller was not
  // told of.
  const std::string id = slot.id();
  RETURN_IF_ERROR(
      entry->journal().Create(*durable_, entry->tenant(), id, entry->spec(), entry->packing()));
  memory.Resize(entry->MemoryBytes());
  entry->set_memory(std::move(memory));
  if (absl::StatusOr<std::string> inserted = store_.Insert(std::move(slot), entry);
      !inserted.ok()) {
    (void)durable_->DeleteSession(entry->tenant(), id);
    return inserted.status();
  }

  *response = std::move(spec);
  response->set_name(absl::StrCat(kNamePrefix, id));
  response->set_storage_state(durable_->durable() ? v1::STORAGE_STATE_STORED
                                                  : v1::STORAGE_STATE_MEMORY);
  response->set_pinned_disk_count(pinned_count);
  response->set_revision(cached.revision);
  StatsToProto(cached.stats, cached.revision, cached.verify_seconds, response->mutable_stats());
  response->mutable_stats()->set_fibre_volume_fraction(
      FibreVolumeFractionOf(*response, cached.stats.disk_count));
  return absl::OkStatus();
}

absl::Status PackingServiceImpl::DoCreateSurfaceSession(grpc::ServerContext* context,
                                                        const Tenant& tenant,
                                                        const v1::Session& session,
                                                        SessionStore::CreateSlot slot,
                                                        v1::Session* response) {
  ASSIGN_OR_RETURN(SurfaceMesh mesh, SurfaceMeshFromProto(session.domain().surface_mesh(),
                                                          "session.domain.surface_mesh"));
  if (session.has_fibre()) {
    return absl::InvalidArgumentError(
        "session.fibre needs a torus domain; surface sessions take session.sizing.uniform or "
        "per_vertex");
  }
  if (session.boundary_conforming() || session.boundary_max_subsegment() != 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(session.boundary_conforming() ? "session.boundary_conforming"
                                                   : "session.boundary_max_subsegment",
                     " needs a polygon domain; unset it for surface sessions"));
  }
  ASSIGN_OR_RETURN(const SurfaceSessionSizing sizing,
                   SurfaceSizingFromProto(session.sizing(), mesh, "session.sizing"));
  const double radius = sizing.radius;  // the smallest radius of a per-vertex sizing
  const SurfaceSizing* per_vertex = sizing.per_vertex.has_value() ? &*sizing.per_vertex : nullptr;
  const double estimate = per_vertex != nullptr ? EstimateSurfaceMpsDiskCount(*per_vertex)
                                                : EstimateSurfaceMpsDiskCount(mesh, radius);
  if (!(estimate <= static_cast<double>(options_.max_disks_per_session))) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "the packing would hold about %.0f disks, over this server's cap of %d; use a larger "
        "radius or a smaller surface",
        estimate, options_.max_disks_per_session));
  }
  // The sampler's work follows its first pieces (edges <= r), not only the disks: a coarse mesh
  // of large or thin triangles at a small radius makes many.
  const double pieces = per_vertex != nullptr ? EstimateSurfaceMpsPieces(*per_vertex)
                                              : EstimateSurfaceMpsPieces(mesh, radius);
  const double max_pieces =
      std::min(kMaxSurfaceMpsPieces,
               kGridCellsPerDisk * static_cast<double>(options_.max_disks_per_session));
  if (!(pieces <= max_pieces)) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "session.sizing: sampling this surface at r = %.17g needs %.0f pieces of edge <= r, over "
        "this server's budget of %.0f; use a larger radius or a finer mesh",
        radius, pieces, max_pieces));
  }
  RETURN_IF_ERROR(store_.ClaimDisks(slot, tenant, estimate));
  const uint64_t seed = session.has_seed() ? session.seed() : RandomSeed();
  // Pieces (about 80 bytes each, twice while splitting), the centres, the grids and the
  // verifier's neighbour lists (about 50 neighbours a disk), and the mesh held.
  const double peak = 2 * 80 * pieces + 400 * estimate +
                      static_cast<double>(mesh.vertices().size()) * sizeof(Point3) +
                      static_cast<double>(mesh.triangle_count()) * 80;
  ASSIGN_OR_RETURN(
      MemoryBudget::Reservation memory,
      budget_.Reserve(peak, absl::StrFormat("a surface create of about %.0f disks", estimate),
                      &tenant));
  const CallControl call(context, &aborting_);
  const auto start = SteadyClock::now();
  absl::StatusOr<SurfacePacking> sampled =
      per_vertex != nullptr ? SampleSurfaceMaximalPoissonDisks(*per_vertex, seed, call.control())
                            : SampleSurfaceMaximalPoissonDisks(mesh, radius, seed, call.control());
  if (!sampled.ok()) return call.Explain(sampled.status());
  const double generate_seconds = SecondsSince(start);
  const auto verify_start = SteadyClock::now();
  absl::StatusOr<SurfacePackingStats> verified =
      VerifySurfacePacking(mesh, *sampled, call.control());
  if (!verified.ok()) return call.Explain(verified.status());
  const PackingStats& stats = verified->stats;
  if (!stats.conflict_free || !stats.maximal) {
    return UnverifiedPackingError("surface sampler", stats, seed);
  }
  const double verify_seconds = SecondsSince(verify_start);
  auto surface = std::make_shared<const SurfaceSession>(
      SurfaceSession{std::move(mesh), *std::move(sampled), *verified, verify_seconds});

  v1::Session spec;
  *spec.mutable_domain() = session.domain();
  *spec.mutable_sizing() = session.sizing();
  spec.set_seed(seed);
  *spec.mutable_create_time() = google::protobuf::util::TimeUtil::GetCurrentTime();
  spec.set_generate_seconds(generate_seconds);
  if (context->IsCancelled()) return absl::CancelledError("the call was cancelled");
  if (call.control().ShouldStop()) return call.Explain(call.control().StopStatus());
  auto entry =
      std::make_shared<SessionEntry>(tenant.name, spec.SerializeAsString(), PlaceholderPacking());
  entry->set_surface(surface);
  entry->set_surface_initial_centres(surface->packing.centres);
  const std::string id = slot.id();
  // Stored (all or nothing: the spec with the mesh, and the packing whole) before anyone can see
  // it, as a planar session is.
  RETURN_IF_ERROR(entry->journal().CreateSurface(*durable_, entry->tenant(), id, entry->spec(),
                                                 surface->packing));
  memory.Resize(entry->MemoryBytes());
  entry->set_memory(std::move(memory));
  if (absl::StatusOr<std::string> inserted = store_.Insert(std::move(slot), entry);
      !inserted.ok()) {
    (void)durable_->DeleteSession(entry->tenant(), id);
    return inserted.status();
  }

  *response = std::move(spec);
  response->set_name(absl::StrCat(kNamePrefix, id));
  response->set_storage_state(durable_->durable() ? v1::STORAGE_STATE_STORED
                                                  : v1::STORAGE_STATE_MEMORY);
  response->set_revision(entry->revision());
  SurfaceStatsToProto(surface->stats, entry->revision(), surface->verify_seconds,
                      response->mutable_stats());
  return absl::OkStatus();
}

grpc::Status PackingServiceImpl::CreateSession(grpc::ServerContext* context,
                                               const v1::CreateSessionRequest* request,
                                               v1::Session* response) {
  return Serve(*context, [&](const Tenant& tenant) {
    return DoCreateSession(context, tenant, *request, response);
  });
}

grpc::Status PackingServiceImpl::GetSession(grpc::ServerContext* context,
                                            const v1::GetSessionRequest* request,
                                            v1::Session* response) {
  return Serve(*context, [&](const Tenant& tenant) -> absl::Status {
    std::string id;
    ASSIGN_OR_RETURN(const std::shared_ptr<SessionEntry> entry,
                     Lookup(tenant, request->name(), &id, /*allow_damaged=*/true));
    return FillSession(context, tenant, id, *entry, response);
  });
}

absl::Status PackingServiceImpl::DoListSessions(grpc::ServerContext* context, const Tenant& tenant,
                                                const v1::ListSessionsRequest& request,
                                                v1::ListSessionsResponse* response) const {
  if (request.page_size() < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "page_size must be >= 0 (0 means ", kDefaultPageSize, "), got ", request.page_size()));
  }
  const int page_size =
      request.page_size() == 0 ? kDefaultPageSize : std::min(request.page_size(), kMaxPageSize);
  ASSIGN_OR_RETURN(const SessionStore::Page page,
                   store_.List(tenant.name, page_size, request.page_token()));
  // Sessions carry their WKT (up to 16 MiB each): a page stops short, with a token, before it
  // would outgrow half the message limit, so every session stays listable.
  const size_t budget = static_cast<size_t>(options_.max_message_bytes) / 2;
  size_t bytes = 0;
  for (const auto& [id, entry] : page.entries) {
    v1::Session session;
    RETURN_IF_ERROR(FillSession(context, tenant, id, *entry, &session));
    const size_t size = session.ByteSizeLong() + 8;  // + tag and length
    if (response->sessions_size() > 0 && bytes + size > budget) {
      response->set_next_page_token(SessionStore::PageTokenAfter(
          response->sessions(response->sessions_size() - 1).name().substr(kNamePrefix.size())));
      return absl::OkStatus();
    }
    bytes += size;
    *response->add_sessions() = std::move(session);
  }
  response->set_next_page_token(page.next_page_token);
  return absl::OkStatus();
}

grpc::Status PackingServiceImpl::ListSessions(grpc::ServerContext* context,
                                              const v1::ListSessionsRequest* request,
                                              v1::ListSessionsResponse* response) {
  return Serve(*context, [&](const Tenant& tenant) {
    return DoListSessions(context, tenant, *request, response);
  });
}

grpc::Status PackingServiceImpl::DeleteSession(grpc::ServerContext* context,
                                               const v1::DeleteSessionRequest* request,
                                               google::protobuf::Empty* response) {
  return Serve(*context, [&](const Tenant& tenant) -> absl::Status {
    std::string id;
    // Held here (loaded under this replica's lease on a shared store) before it can go.
    RETURN_IF_ERROR(Lookup(tenant, request->name(), &id, /*allow_damaged=*/true).status());
    // Gone from the durable store first: an error there keeps the session whole in both.
    RETURN_IF_ERROR(store_.Erase(tenant.name, id, [&] {
      const absl::Status deleted = durable_->DeleteSession(tenant.name, id);
      return absl::IsNotFound(deleted) ? absl::OkStatus() : deleted;
    }));
    // A large packing was just freed (unless a reader still holds it); return it to the system.
    ReleaseFreedMemory();
    return absl::OkStatus();
  });
}

grpc::Status PackingServiceImpl::GetStats(grpc::ServerContext* context,
                                          const v1::GetStatsRequest* request,
                                          v1::PackingStats* response) {
  return Serve(*context, [&](const Tenant& tenant) -> absl::Status {
    ASSIGN_OR_RETURN(const std::shared_ptr<SessionEntry> entry, Lookup(tenant, request->name()));
    if (entry->is_surface()) {
      const auto [surface, revision] = entry->SurfaceSnapshot();
      SurfaceStatsToProto(surface->stats, revision, surface->verify_seconds, response);
      return absl::OkStatus();
    }
    ASSIGN_OR_RETURN(const CachedStats stats,
                     StatsOf(context, &aborting_, *entry, &budget_, &tenant));
    StatsToProto(stats.stats, stats.revision, stats.verify_seconds, response);
    // Only a fibre session's (small, torus) spec is decoded: a polygon's may hold 16 MiB of WKT.
    if (SpecHasFibre(entry->spec())) {
      v1::Session spec;
      if (!spec.ParseFromString(entry->spec())) {
        return absl::InternalError("a stored session could not be decoded");
      }
      response->set_fibre_volume_fraction(FibreVolumeFractionOf(spec, stats.stats.disk_count));
    }
    return absl::OkStatus();
  });
}

absl::Status PackingServiceImpl::DoStreamPoints(grpc::ServerContext* context, const Tenant& tenant,
                                                const v1::StreamPointsRequest& request,
                                                grpc::ServerWriter<v1::PointsChunk>* writer) const {
  ASSIGN_OR_RETURN(const std::shared_ptr<SessionEntry> entry, Lookup(tenant, request.name()));
  // One snapshot copied under the shared lock: the chunks agree on the revision, and a slow
  // client never holds the lock against writers.
  std::vector<double> xyr;
  std::vector<double> z;  // surface sessions only
  int64_t revision = 0;
  MemoryBudget::Reservation memory;
  if (entry->is_surface()) {
    // Each revision's session is immutable: copied from it without the lock.
    const auto [surface, surface_revision] = entry->SurfaceSnapshot();
    const SurfacePacking& packing = surface->packing;
    ASSIGN_OR_RETURN(memory,
                     budget_.Reserve(32.0 * static_cast<double>(packing.centres.size()) + (2 << 20),
                                     absl::StrCat("a StreamPoints of ", request.name()), &tenant));
    revision = surface_revision;
    for (size_t i = 0; i < packing.centres.size(); ++i) {
      const Point3& c = packing.centres[i];
      xyr.insert(xyr.end(), {c.x, c.y, packing.radius_of(i)});  // r_i when variable
      z.push_back(c.z);
    }
  } else {
    const std::shared_lock<SessionMutex> lock(entry->mutex());
    const Packing& packing = entry->packing();
    // The snapshot's 24 bytes a disk, and a chunk in flight.
    ASSIGN_OR_RETURN(memory,
                     budget_.Reserve(24.0 * static_cast<double>(packing.size()) + (2 << 20),
                                     absl::StrCat("a StreamPoints of ", request.name()), &tenant));
    revision = entry->revision();
    xyr.resize(static_cast<size_t>(packing.size()) * 3);
    for (int32_t i = 0; i < packing.size(); ++i) {
      const Point2 c = packing.center(i);
      xyr[3 * static_cast<size_t>(i)] = c.x;
      xyr[3 * static_cast<size_t>(i) + 1] = c.y;
      xyr[3 * static_cast<size_t>(i) + 2] = packing.radius(i);
    }
  }
  const int64_t total = static_cast<int64_t>(xyr.size() / 3);
  const int64_t per_chunk = z.empty() ? kDisksPerChunk : kSurfaceDisksPerChunk;
  int64_t offset = 0;
  do {
    if (context->IsCancelled()) return absl::CancelledError("the call was cancelled");
    if (aborting_.load(std::memory_order_relaxed)) {
      return absl::UnavailableError("the server is shutting down and stopped this stream");
    }
    const int64_t count = std::min<int64_t>(per_chunk, total - offset);
    v1::PointsChunk chunk;
    chunk.set_offset(offset);
    chunk.set_total(total);
    chunk.set_revision(revision);
    chunk.mutable_xyr()->Add(xyr.begin() + 3 * offset, xyr.begin() + 3 * (offset + count));
    if (!z.empty()) chunk.mutable_z()->Add(z.begin() + offset, z.begin() + offset + count);
    if (!writer->Write(chunk)) {
      return absl::CancelledError("the client stopped reading the stream");
    }
    offset += count;
  } while (offset < total);
  return absl::OkStatus();
}

grpc::Status PackingServiceImpl::StreamPoints(grpc::ServerContext* context,
                                              const v1::StreamPointsRequest* request,
                                              grpc::ServerWriter<v1::PointsChunk>* writer) {
  // No ReleaseFreedMemory here: measured, trimming after every stream tripled its cost while the
  // snapshot's pages (24 bytes a disk) are reused by the next one anyway.
  return Serve(*context, [&](const Tenant& tenant) {
    return DoStreamPoints(context, tenant, *request, writer);
  });
}

absl::Status PackingServiceImpl::DoTune(grpc::ServerContext* context, const Tenant& tenant,
                                        const v1::TuneRequest& request,
                                        grpc::ServerWriter<v1::TuneProgress>* writer) {
  ASSIGN_OR_RETURN(const bool non_obtuse, NonObtuseObjective(request));
  std::optional<TuningOptions> density_options;
  std::optional<NonObtuseOptions> mesh_options;
  if (non_obtuse) {
    ASSIGN_OR_RETURN(mesh_options, NonObtuseOptionsFromProto(request));
  } else {
    ASSIGN_OR_RETURN(density_options, TuningOptionsFromProto(request));
  }
  // --tune-threads: a turn first (within the call's deadline), one thread a Tune.
  std::unique_ptr<std::counting_semaphore<1024>, void (*)(std::counting_semaphore<1024>*)> turn(
      nullptr, [](std::counting_semaphore<1024>* turns) { turns->release(); });
  if (tune_turns_ != nullptr) {
    while (!tune_turns_->try_acquire_for(std::chrono::milliseconds(50))) {
      if (context->IsCancelled()) return absl::CancelledError("the call was cancelled");
      if (std::chrono::system_clock::now() >= context->deadline()) {
        return absl::DeadlineExceededError(
            absl::StrCat("the deadline passed while the Tune waited for one of this server's ",
                         options_.tune_threads, " tuning threads (--tune-threads)"));
      }
    }
    turn.reset(tune_turns_.get());
    if (density_options.has_value()) density_options->threads = options_.tune_threads;
  }
  std::string id;
  ASSIGN_OR_RETURN(const std::shared_ptr<SessionEntry> entry, Lookup(tenant, request.name(), &id));
  if (entry->is_surface() && request.target_fibre_volume_fraction() != 0) {
    return absl::InvalidArgumentError(
        "target_fibre_volume_fraction needs a fibre session; surface sessions take "
        "target_density or TUNE_OBJECTIVE_NON_OBTUSE");
  }
  if (!entry->TryStartTuning()) {
    return absl::AbortedError(absl::StrCat("session ", request.name(),
                                           " is being tuned by another call; wait for it or "
                                           "cancel it"));
  }
  const TuningClaim claim(entry.get());
  // A DeleteSession between Lookup and the claim has won: do not tune a session nobody can see.
  absl::StatusOr<std::shared_ptr<SessionEntry>> stored = store_.Get(tenant.name, id);
  if (!stored.ok() || *stored != entry) {
    return absl::NotFoundError(absl::StrCat("session \"", request.name(), "\" was deleted"));
  }
  v1::Session spec;
  if (!spec.ParseFromString(entry->spec())) {
    return absl::InternalError("a stored session could not be decoded");
  }
  if (entry->is_surface()) {
    return DoTuneSurface(context, tenant, request, mesh_options, density_options, entry, id, spec,
                         writer);
  }
  if (non_obtuse && request.target_fibre_volume_fraction() != 0) {
    return absl::InvalidArgumentError(
        "target_fibre_volume_fraction is a target of the density objective; leave it 0 with "
        "TUNE_OBJECTIVE_NON_OBTUSE");
  }
  if (!non_obtuse) RETURN_IF_ERROR(ApplyFibreTarget(request, spec, &*density_options));
  // Non-obtuse tuning changes the disk count by a few percent, mostly down: only a density target
  // is checked against the tenant's disk quota.
  if (density_options.has_value() && tenant.quota.max_disks > 0) {
    // Upwards the session grows to about n target / density (as EstimateTunePeakBytes assumes).
    const double target = density_options->target_density;
    double n = 0;
    double grown = 0;
    {
      const std::shared_lock<SessionMutex> lock(entry->mutex());
      n = static_cast<double>(entry->packing().size());
      const double density = entry->packing().density();
      grown = density > 0 && target > density ? n * (target / density - 1) : 0.0;
    }
    const auto held = static_cast<double>(store_.TenantDisks(tenant.name));
    if (!(held + grown <= static_cast<double>(tenant.quota.max_disks))) {
      return absl::ResourceExhaustedError(absl::StrFormat(
          "tuning %s to density %.4g would add about %.0f disks to the %.0f tenant %s holds, over "
          "its quota of max_disks %d; aim lower or delete sessions",
          request.name(), target, grown, held, tenant.name, tenant.quota.max_disks));
    }
  }

  const CallControl call(context, &aborting_);
  std::optional<DensityTuneWork> density;
  std::optional<NonObtuseTuneWork> mesh;
  int64_t revision = 0;
  MemoryBudget::Reservation memory;
  {
    // Only this call writes the packing (the claim), so a shared lock suffices to set up.
    const std::shared_lock<SessionMutex> lock(entry->mutex());
    const Packing& packing = entry->packing();
    // Reserved before the tuner allocates; the session's own share is re-sized at the end.
    // Non-obtuse tuning holds a live triangulation and builds the mesh at its start and end:
    // about two meshes' worth (not measured separately).
    const double estimate = non_obtuse
                                ? 2 * EstimateMeshPeakBytes(packing)
                                : EstimateTunePeakBytes(packing, density_options->target_density);
    ASSIGN_OR_RETURN(
        memory, budget_.Reserve(estimate, absl::StrCat("a Tune of ", request.name()), &tenant));
    revision = entry->revision();
    // The same session seed and sequence of Tune requests give the same packings, and each Tune
    // on a session draws anew. Not the revision: how far it advances depends on time slices.
    const uint64_t seed =
        SplitMix64Hash(SplitMix64Hash(spec.seed()) ^ static_cast<uint64_t>(entry->tunes_started()));
    if (non_obtuse) {
      mesh_options->seed = seed;
      absl::StatusOr<NonObtuseTuner> created =
          NonObtuseTuner::Create(packing, *mesh_options, call.control());
      if (!created.ok()) return call.Explain(created.status());
      mesh.emplace(*std::move(created));
    } else {
      density_options->seed = seed;
      absl::StatusOr<DensityTuner> created = DensityTuner::Create(packing, *density_options);
      if (!created.ok()) return created.status();
      density.emplace(*std::move(created));
    }
  }
  // Stored first, so that a restart seeds the next Tune as this process would have; a store that
  // cannot be written refuses the Tune here, before any work.
  if (absl::Status stored = durable_->SetTunesStarted(tenant.name, id, entry->tunes_started() + 1);
      !stored.ok()) {
    return absl::Status(stored.code(), absl::StrCat(stored.message(),
                                                    "; the session stays at "
                                                    "revision ",
                                                    revision));
  }
  entry->count_tune_started();

  TuneWork& work = non_obtuse ? static_cast<TuneWork&>(*mesh) : *density;
  // The metrics' tune throughput: changes counted at each progress report and at the end.
  int64_t counted_changes = 0;
  const auto count_changes = [&] {
    const int64_t applied = work.applied();
    tune_changes_.fetch_add(applied - counted_changes, std::memory_order_relaxed);
    counted_changes = applied;
  };
  absl::StatusOr<DrivenTune> driven =
      DriveTune(*entry, id, *durable_, work, revision, call, *context, [&](int64_t at) {
        count_changes();
        v1::TuneProgress message;
        if (non_obtuse) {
          NonObtuseProgressToProto(mesh->progress(), at, &message);
        } else {
          TuneProgressToProto(density->progress(), at, &message);
          message.set_fibre_volume_fraction(
              FibreVolumeFractionOf(spec, density->progress().disk_count));
        }
        return writer->Write(message);
      });
  count_changes();
  v1::TuneProgress last;
  if (driven.ok()) {
    if (non_obtuse) {
      NonObtuseResultToProto(mesh->result(), driven->revision, &last);
    } else {
      TuneProgressToProto(density->result().progress, driven->revision, &last);
      last.set_stop_reason(StopReasonToProto(density->result().stop));
      last.set_fibre_volume_fraction(
          FibreVolumeFractionOf(spec, density->result().progress.disk_count));
    }
  }
  // The tuner's work (void and corner buffers, the live mesh) is freed here, not at the next
  // create.
  density.reset();
  mesh.reset();
  ReleaseFreedMemory();
  {
    const std::unique_lock<SessionMutex> lock(entry->mutex());
    entry->UpdateMemory();
  }
  if (!driven.ok()) return driven.status();
  revision = driven->revision;
  last.set_done(true);
  {
    // This call holds the claim: the revision verified is the one it reached.
    ASSIGN_OR_RETURN(const CachedStats stats,
                     StatsOf(context, &aborting_, *entry, /*budget=*/nullptr));
    if (!stats.stats.conflict_free || !stats.stats.maximal) {
      return absl::InternalError(absl::StrFormat(
          "tuning left a packing that failed verification at revision %d (conflict_free = %s, "
          "maximal = %s, min_distance_ratio = %.17g, max_gap_ratio = %.17g); please report this "
          "with the session's create request and this Tune request",
          stats.revision, stats.stats.conflict_free ? "true" : "false",
          stats.stats.maximal ? "true" : "false", stats.stats.min_distance_ratio,
          stats.stats.max_gap_ratio));
    }
    StatsToProto(stats.stats, stats.revision, stats.verify_seconds, last.mutable_stats());
    last.mutable_stats()->set_fibre_volume_fraction(
        FibreVolumeFractionOf(spec, stats.stats.disk_count));
  }
  if (!writer->Write(last)) return absl::CancelledError("the client stopped reading the stream");
  return absl::OkStatus();
}

absl::Status PackingServiceImpl::DoTuneSurface(grpc::ServerContext* context, const Tenant& tenant,
                                               const v1::TuneRequest& request,
                                               const std::optional<NonObtuseOptions>& mesh_options,
                                               const std::optional<TuningOptions>& density_options,
                                               const std::shared_ptr<SessionEntry>& entry,
                                               const std::string& id, const v1::Session& spec,
                                               grpc::ServerWriter<v1::TuneProgress>* writer) {
  const CallControl call(context, &aborting_);
  // The claim: this call alone writes the surface session, so it reads it without the lock.
  const std::shared_ptr<const SurfaceSession> surface = entry->surface();
  const int64_t revision = entry->revision();
  const auto disks = static_cast<double>(surface->packing.centres.size());
  double grown = 0;  // disks a density target adds, about
  if (density_options.has_value()) {
    const double density = surface->stats.stats.density;
    const double target = density_options->target_density;
    grown = density > 0 && target > density ? disks * (target / density - 1) : 0.0;
    const auto held = static_cast<double>(store_.TenantDisks(tenant.name));
    if (tenant.quota.max_disks > 0 &&
        !(held + grown <= static_cast<double>(tenant.quota.max_disks))) {
      return absl::ResourceExhaustedError(absl::StrFormat(
          "tuning %s to density %.4g would add about %.0f disks to the %.0f tenant %s holds, over "
          "its quota of max_disks %d; aim lower or delete sessions",
          request.name(), target, grown, held, tenant.name, tenant.quota.max_disks));
    }
  }
  // The tuner's copy, its live mesh (about as much as a GetMesh) and a revision in flight.
  ASSIGN_OR_RETURN(
      MemoryBudget::Reservation memory,
      budget_.Reserve(1400.0 * (disks + grown) +
                          160.0 * static_cast<double>(surface->mesh.triangle_count()) + (4 << 20),
                      absl::StrCat("a Tune of ", request.name()), &tenant));
  const uint64_t seed =
      SplitMix64Hash(SplitMix64Hash(spec.seed()) ^ static_cast<uint64_t>(entry->tunes_started()));
  const auto refused = [&](const absl::Status& status) {
    return absl::IsFailedPrecondition(status) || absl::IsUnimplemented(status)
               ? absl::Status(status.code(), absl::StrCat(request.name(), ": ", status.message()))
               : call.Explain(status);
  };
  // A variable packing is tuned with its sizing, the session's per-vertex radii.
  std::optional<SurfaceSizing> sizing;
  if (surface->packing.variable()) {
    absl::StatusOr<SurfaceSessionSizing> session_sizing =
        SurfaceSizingFromProto(spec.sizing(), surface->mesh, "session.sizing");
    if (!session_sizing.ok() || !session_sizing->per_vertex.has_value()) {
      return absl::InternalError("a variable surface session's sizing could not be read back");
    }
    sizing = *std::move(session_sizing->per_vertex);
  }
  std::optional<SurfaceNonObtuseTuneWork> mesh;
  std::optional<SurfaceDensityTuneWork> density;
  if (mesh_options.has_value()) {
    NonObtuseOptions options = *mesh_options;
    options.seed = seed;
    absl::StatusOr<SurfaceNonObtuseTuner> created =
        sizing.has_value()
            ? SurfaceNonObtuseTuner::Create(*sizing, surface->packing, options, call.control())
            : SurfaceNonObtuseTuner::Create(surface->mesh, surface->packing, options,
                                            call.control());
    if (!created.ok()) return refused(created.status());
    mesh.emplace(*std::move(created));
  } else {
    TuningOptions options = *density_options;
    options.seed = seed;
    absl::StatusOr<SurfaceDensityTuner> created =
        sizing.has_value()
            ? SurfaceDensityTuner::Create(*sizing, surface->packing, options, call.control())
            : SurfaceDensityTuner::Create(surface->mesh, surface->packing, options, call.control());
    if (!created.ok()) return refused(created.status());
    density.emplace(*std::move(created));
  }
  // Stored first, so that a restart seeds the next Tune as this process would have; a store that
  // cannot be written refuses the Tune here, before any work.
  if (absl::Status stored = durable_->SetTunesStarted(tenant.name, id, entry->tunes_started() + 1);
      !stored.ok()) {
    return absl::Status(stored.code(), absl::StrCat(stored.message(),
                                                    "; the session stays at revision ", revision));
  }
  entry->count_tune_started();
  SurfaceTuneWork& work = mesh.has_value() ? static_cast<SurfaceTuneWork&>(*mesh) : *density;
  int64_t counted_changes = 0;
  const auto count_changes = [&] {
    const int64_t applied = work.applied();
    tune_changes_.fetch_add(applied - counted_changes, std::memory_order_relaxed);
    counted_changes = applied;
  };
  absl::StatusOr<DrivenTune> driven =
      DriveSurfaceTune(*entry, id, *durable_, work, revision, call, *context, [&](int64_t at) {
        count_changes();
        v1::TuneProgress message;
        if (mesh.has_value()) {
          NonObtuseProgressToProto(mesh->progress(), at, &message);
        } else {
          TuneProgressToProto(density->progress(), at, &message);
        }
        return writer->Write(message);
      });
  count_changes();
  v1::TuneProgress last;
  if (driven.ok()) {
    if (mesh.has_value()) {
      SurfaceNonObtuseResultToProto(mesh->result(), driven->revision, &last);
    } else {
      TuneProgressToProto(density->result().progress, driven->revision, &last);
      last.set_stop_reason(StopReasonToProto(density->result().stop));
    }
  }
  // The tuner's live mesh is freed before the final message.
  mesh.reset();
  density.reset();
  ReleaseFreedMemory();
  {
    const std::unique_lock<SessionMutex> lock(entry->mutex());
    entry->UpdateMemory();
  }
  if (!driven.ok()) return driven.status();
  last.set_done(true);
  const auto [now, now_revision] = entry->SurfaceSnapshot();
  SurfaceStatsToProto(now->stats, now_revision, now->verify_seconds, last.mutable_stats());
  if (!writer->Write(last)) return absl::CancelledError("the client stopped reading the stream");
  return absl::OkStatus();
}

grpc::Status PackingServiceImpl::Tune(grpc::ServerContext* context, const v1::TuneRequest* request,
                                      grpc::ServerWriter<v1::TuneProgress>* writer) {
  return Serve(*context,
               [&](const Tenant& tenant) { return DoTune(context, tenant, *request, writer); });
}

absl::Status PackingServiceImpl::DoGetMesh(grpc::ServerContext* context, const Tenant& tenant,
                                           const v1::GetMeshRequest& request,
                                           grpc::ServerWriter<v1::MeshChunk>* writer) const {
  ASSIGN_OR_RETURN(const std::shared_ptr<SessionEntry> entry, Lookup(tenant, request.name()));
  if (entry->is_surface()) {
    return DoGetSurfaceMesh(context, tenant, request, *entry, writer);
  }
  // A copy of the packing taken under the shared lock (one revision; Packing::MemoryBytes more
  // for the call's duration), so a Tune is not held up while the mesh is built.
  std::optional<Packing> snapshot;
  int64_t snapshot_revision = 0;
  MemoryBudget::Reservation memory;
  {
    const std::shared_lock<SessionMutex> lock(entry->mutex());
    // Reserved before the snapshot and the mesh allocate, held until the last chunk is sent.
    ASSIGN_OR_RETURN(memory,
                     budget_.Reserve(EstimateMeshPeakBytes(entry->packing()),
                                     absl::StrCat("a GetMesh of ", request.name()), &tenant));
    snapshot.emplace(entry->packing());
    snapshot_revision = entry->revision();
  }
  const Packing& packing = *snapshot;
  const std::vector<Point2>& initial = entry->initial_centers();  // immutable: no lock needed
  TriangleMesh mesh;
  v1::MeshChunk first;
  {
    const CallControl call(context, &aborting_);
    absl::StatusOr<TriangleMesh> built = DelaunayMesh(packing, call.control());
    if (!built.ok()) return call.Explain(built.status());
    mesh = *std::move(built);
    MeshQualityOptions options;
    // Edge lengths in units of the largest radius: MPS edges then lie in [1, 2].
    options.edge_length_unit = packing.max_radius();
    ASSIGN_OR_RETURN(const MeshQuality quality, ComputeMeshQuality(mesh, options));
    MeshQualityToProto(quality, first.mutable_quality());
    absl::StatusOr<ReferenceComparison> reference =
        CompareWithInitial(packing.domain(), packing.centers(), initial, call.control());
    if (!reference.ok()) return call.Explain(reference.status());
    ReferenceComparisonToProto(*reference, first.mutable_reference());
    first.set_revision(snapshot_revision);
  }
  snapshot.reset();
  // The triangulation (about 200 bytes a disk) and the snapshot are freed by now.
  ReleaseFreedMemory();
  first.set_triangle_count(mesh.triangle_count());
  first.set_vertex_count(static_cast<int64_t>(mesh.vertices.size()));
  first.set_period(mesh.period);

  return StreamMeshChunks(context, std::move(first), mesh.triangles, mesh.offsets, mesh.period,
                          writer);
}

absl::Status PackingServiceImpl::StreamMeshChunks(
    grpc::ServerContext* context, v1::MeshChunk first,
    const std::vector<std::array<int32_t, 3>>& triangles,
    const std::vector<std::array<PeriodOffset, 3>>& offsets, double period,
    grpc::ServerWriter<v1::MeshChunk>* writer) const {
  const auto total = static_cast<int64_t>(triangles.size());
  const int64_t revision = first.revision();
  const int64_t vertex_count = first.vertex_count();
  int64_t offset = 0;
  do {
    if (context->IsCancelled()) return absl::CancelledError("the call was cancelled");
    if (aborting_.load(std::memory_order_relaxed)) {
      return absl::UnavailableError("the server is shutting down and stopped this stream");
    }
    const int64_t count = std::min<int64_t>(kTrianglesPerChunk, total - offset);
    v1::MeshChunk chunk;
    if (offset == 0) {
      chunk = std::move(first);
    } else {
      chunk.set_revision(revision);
      chunk.set_triangle_count(total);
      chunk.set_vertex_count(vertex_count);
      chunk.set_period(period);
    }
    chunk.set_triangle_offset(offset);
    chunk.mutable_triangles()->Reserve(static_cast<int>(3 * count));
    for (int64_t t = offset; t < offset + count; ++t) {
      for (const int32_t v : triangles[static_cast<size_t>(t)]) chunk.add_triangles(v);
      if (!offsets.empty()) {
        for (const PeriodOffset& o : offsets[static_cast<size_t>(t)]) {
          chunk.add_offsets(o.x);
          chunk.add_offsets(o.y);
        }
      }
    }
    if (!writer->Write(chunk)) return absl::CancelledError("the client stopped reading the stream");
    offset += count;
  } while (offset < total);
  return absl::OkStatus();
}

absl::Status PackingServiceImpl::DoGetSurfaceMesh(grpc::ServerContext* context,
                                                  const Tenant& tenant,
                                                  const v1::GetMeshRequest& request,
                                                  const SessionEntry& entry,
                                                  grpc::ServerWriter<v1::MeshChunk>* writer) const {
  const auto [snapshot, revision] = entry.SurfaceSnapshot();
  const SurfaceSession& surface = *snapshot;
  // The neighbour lists (about 50 a disk), the triple points and the mesh; then the reference
  // comparison's grid (a hashed cell and a link a point, about 64 bytes) over either set.
  const std::vector<Point3>& initial = entry.surface_initial_centres();  // immutable: no lock
  ASSIGN_OR_RETURN(MemoryBudget::Reservation memory,
                   budget_.Reserve(600.0 * static_cast<double>(surface.packing.centres.size()) +
                                       64.0 * static_cast<double>(initial.size()) + (2 << 20),
                                   absl::StrCat("a GetMesh of ", request.name()), &tenant));
  const CallControl call(context, &aborting_);
  absl::StatusOr<SurfaceTriangleMesh> mesh =
      RestrictedDelaunayMesh(surface.mesh, surface.packing, call.control());
  if (!mesh.ok()) {
    return absl::IsFailedPrecondition(mesh.status())
               ? absl::FailedPreconditionError(
                     absl::StrCat(request.name(), ": ", mesh.status().message()))
               : call.Explain(mesh.status());
  }
  v1::MeshChunk first;
  MeshQualityToProto(SurfaceMeshQuality(*mesh, surface.packing.max_radius()),
                     first.mutable_quality());
  absl::StatusOr<ReferenceComparison> reference =
      CompareSurfaceWithInitial(surface.mesh, surface.packing.centres, initial, call.control());
  if (!reference.ok()) return call.Explain(reference.status());
  ReferenceComparisonToProto(*reference, first.mutable_reference());
  first.set_revision(revision);
  first.set_triangle_count(static_cast<int64_t>(mesh->triangles.size()));
  first.set_vertex_count(static_cast<int64_t>(mesh->vertices.size()));
  return StreamMeshChunks(context, std::move(first), mesh->triangles, {}, 0, writer);
}

grpc::Status PackingServiceImpl::GetMesh(grpc::ServerContext* context,
                                         const v1::GetMeshRequest* request,
                                         grpc::ServerWriter<v1::MeshChunk>* writer) {
  return Serve(*context,
               [&](const Tenant& tenant) { return DoGetMesh(context, tenant, *request, writer); });
}

absl::Status PackingServiceImpl::DoAnalyze(grpc::ServerContext* context, const Tenant& tenant,
                                           const v1::AnalyzeRequest& request,
                                           v1::Analysis* response) const {
  if (request.max_frequency() < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "max_frequency must be >= 0 (0 means ceil(2.5 sqrt(N))), got ", request.max_frequency()));
  }
  if (request.rdf_bins() < 0 || request.rdf_bins() > kMaxRdfBins) {
    return absl::InvalidArgumentError(absl::StrCat("rdf_bins must be in [1, ", kMaxRdfBins,
                                                   "] (0 means 100), got ", request.rdf_bins()));
  }
  const double rdf_max = request.rdf_max_distance();
  if (!std::isfinite(rdf_max) || rdf_max < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "rdf_max_distance must be finite and > 0, in units of the hexagonal spacing (0 means 4), "
        "got ",
        rdf_max));
  }
  ASSIGN_OR_RETURN(const std::shared_ptr<SessionEntry> entry, Lookup(tenant, request.name()));
  if (entry->is_surface()) return DoAnalyzeSurface(context, tenant, request, *entry, response);
  // Analysed on a copy taken under the shared lock, so a Tune is not held up meanwhile.
  std::optional<Packing> snapshot;
  int64_t revision = 0;
  MemoryBudget::Reservation memory;
  {
    const std::shared_lock<SessionMutex> lock(entry->mutex());
    // Reserved before the snapshot and the periodogram allocate. The frequency is checked again
    // below, on the snapshot, with the same disk count.
    const Packing& held = entry->packing();
    int m = 0;
    if (held.domain().periodic()) {
      ASSIGN_OR_RETURN(m, PeriodogramMaxFrequency(held.size(), request.max_frequency()));
    }
    // The fibre descriptors triangulate the copy for the Voronoi cells, as GetMesh does.
    ASSIGN_OR_RETURN(
        memory, budget_.Reserve(
                    EstimateAnalysisPeakBytes(held, m, request.include_spectrum_image()) +
                        (request.include_fibre_descriptors() ? EstimateMeshPeakBytes(held) : 0.0),
                    absl::StrCat("an Analyze of ", request.name()), &tenant));
    snapshot.emplace(entry->packing());
    revision = entry->revision();
  }
  const Packing& packing = *snapshot;
  const int64_t n = packing.size();
  response->set_revision(revision);
  response->set_disk_count(n);
  absl::StatusOr<OrientationalOrder> order = BondOrientationalOrder(packing);
  if (!order.ok()) {
    return absl::Status(order.status().code(),
                        absl::StrCat("psi6: ", order.status().message(), " (the session has ", n,
                                     "); use a smaller radius"));
  }
  response->set_psi6_global(order->global_psi6);
  response->set_psi6_mean_local(order->mean_local_psi6);

  // Checked before any long work: the spectrum's size and the image's bytes.
  const bool periodic = packing.domain().periodic();
  int m = 0;
  if (periodic) {
    ASSIGN_OR_RETURN(m, PeriodogramMaxFrequency(n, request.max_frequency()));
    if (request.include_spectrum_image()) {
      RETURN_IF_ERROR(SpectrumImageFits(m, options_.max_message_bytes));
    }
  }

  const CallControl call(context, &aborting_);
  RadialDistributionOptions rdf_options;
  if (request.rdf_bins() > 0) rdf_options.bins = request.rdf_bins();
  if (rdf_max > 0) rdf_options.max_distance = rdf_max;
  rdf_options.shrink_to_fit = rdf_max == 0;
  RETURN_IF_ERROR(SetRadialDistribution(
      ComputeRadialDistribution(packing, rdf_options, call.control()), rdf_max, call, response));
  if (request.include_fibre_descriptors()) {
    v1::Session spec;
    if (!spec.ParseFromString(entry->spec())) {
      return absl::InternalError("a stored session could not be decoded");
    }
    absl::StatusOr<FibreDescriptorOptions> options = FibreDescriptorOptionsFor(spec, packing);
    if (!options.ok()) {
      response->set_fibre_descriptors_unavailable_reason(std::string(options.status().message()));
    } else {
      absl::StatusOr<FibreDescriptors> descriptors =
          ComputeFibreDescriptors(packing, *options, call.control());
      if (!descriptors.ok()) return call.Explain(descriptors.status());
      FibreDescriptorsToProto(*descriptors, response->mutable_fibre_descriptors());
    }
  }

  if (!periodic) {
    response->set_spectrum_unavailable_reason(
        "the periodogram is defined on the periodic square only; this session's domain is a "
        "polygon");
    return absl::OkStatus();
  }
  absl::StatusOr<Periodogram> periodogram = ComputePeriodogram(packing, m, call.control());
  if (!periodogram.ok()) return call.Explain(periodogram.status());
  const RadialSpectrum spectrum = RadialAverage(*periodogram);
  response->set_max_frequency(m);
  response->mutable_frequency()->Add(spectrum.frequency.begin(), spectrum.frequency.end());
  response->mutable_power()->Add(spectrum.power.begin(), spectrum.power.end());
  response->mutable_anisotropy_db()->Add(spectrum.anisotropy_db.begin(),
                                         spectrum.anisotropy_db.end());
  response->set_low_frequency_power(LowFrequencyPower(spectrum));
  const SpectrumPeak peak = PeakOf(spectrum);
  response->set_peak_power(peak.power);
  response->set_peak_frequency(peak.frequency);
  if (request.include_spectrum_image()) {
    response->set_spectrum_image_side(periodogram->width());
    google::protobuf::RepeatedField<float>* image = response->mutable_spectrum_image();
    image->Reserve(static_cast<int>(periodogram->power.size()));
    for (const double p : periodogram->power) image->AddAlreadyReserved(static_cast<float>(p));
  }
  return absl::OkStatus();
}

absl::Status PackingServiceImpl::DoAnalyzeSurface(grpc::ServerContext* context,
                                                  const Tenant& tenant,
                                                  const v1::AnalyzeRequest& request,
                                                  const SessionEntry& entry,
                                                  v1::Analysis* response) const {
  // The revision's value is immutable: held, it needs no copy and no lock.
  const auto [snapshot, revision] = entry.SurfaceSnapshot();
  const SurfaceSession& surface = *snapshot;
  const auto n = static_cast<int64_t>(surface.packing.centres.size());
  // The neighbour grid (a hashed cell and a link a disk) and the reference flags; the boundary
  // edges' map (three edges a triangle) on an open surface; the bins.
  ASSIGN_OR_RETURN(
      const MemoryBudget::Reservation memory,
      budget_.Reserve(96.0 * static_cast<double>(n) +
                          (surface.mesh.boundary_edge_count() > 0
                               ? 100.0 * static_cast<double>(surface.mesh.triangle_count())
                               : 0.0) +
                          16.0 * kMaxRdfBins + (1 << 20),
                      absl::StrCat("an Analyze of ", request.name()), &tenant));
  response->set_revision(revision);
  response->set_disk_count(n);
  const CallControl call(context, &aborting_);
  absl::StatusOr<double> psi6 = SurfaceMeanLocalPsi6(surface.mesh, surface.packing, call.control());
  if (!psi6.ok()) {
    if (!absl::IsFailedPrecondition(psi6.status())) return call.Explain(psi6.status());
    return absl::FailedPreconditionError(absl::StrCat(
        "psi6: ", psi6.status().message(), " (the session has ", n, "); use a smaller radius"));
  }
  response->set_psi6_mean_local(*psi6);
  response->set_psi6_global_unavailable_reason(
      "psi6_global needs one frame of directions for every disk; on a surface each disk's "
      "tangent plane has its own (no field of directions is continuous over a sphere), so only "
      "psi6_mean_local, whose |psi6_j| does not depend on the frame, is given");

  RadialDistributionOptions rdf_options;
  if (request.rdf_bins() > 0) rdf_options.bins = request.rdf_bins();
  const double rdf_max = request.rdf_max_distance();
  if (rdf_max > 0) rdf_options.max_distance = rdf_max;
  RETURN_IF_ERROR(SetRadialDistribution(
      ComputeSurfaceRadialDistribution(surface.mesh, surface.packing, rdf_options, call.control()),
      rdf_max, call, response));
  if (request.include_fibre_descriptors()) {
    response->set_fibre_descriptors_unavailable_reason(
        "the fibre descriptors need a torus session; this session's domain is a surface");
  }
  response->set_spectrum_unavailable_reason(
      "the periodogram is defined on the periodic square only (its frequencies are the torus's "
      "Fourier modes); this session's domain is a surface");
  return absl::OkStatus();
}

grpc::Status PackingServiceImpl::Analyze(grpc::ServerContext* context,
                                         const v1::AnalyzeRequest* request,
                                         v1::Analysis* response) {
  return Serve(*context, [&](const Tenant& tenant) {
    return DoAnalyze(context, tenant, *request, response);
  });
}

void SetServingStatus(grpc::Server& server, bool serving) {
  grpc::HealthCheckServiceInterface* health = server.GetHealthCheckService();
  if (health == nullptr) return;
  health->SetServingStatus(serving);  // every name set so far, "" among them
  health->SetServingStatus("", serving);
  health->SetServingStatus(v1::PackingService::service_full_name(), serving);
}

}  // namespace disktune

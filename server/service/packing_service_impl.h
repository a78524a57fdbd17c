// The PackingService handlers: validate, convert, call the engine, convert, return.
#ifndef DISKTUNE_SERVER_SERVICE_PACKING_SERVICE_IMPL_H_
#define DISKTUNE_SERVER_SERVICE_PACKING_SERVICE_IMPL_H_

#include <array>
#include <atomic>
#include <chrono>
#include <memory>
#include <optional>
#include <ostream>
#include <semaphore>
#include <string>
#include <vector>

#include "absl/functional/function_ref.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "disktune/v1/packing_service.grpc.pb.h"
#include "grpcpp/server.h"
#include "server/engine/mesh/delaunay_mesh.h"
#include "server/engine/nonobtuse/non_obtuse_tuner.h"
#include "server/engine/tuning/density_tuner.h"
#include "server/service/authenticator.h"
#include "server/service/durable_store.h"
#include "server/service/memory_budget.h"
#include "server/service/server_options.h"
#include "server/service/session_store.h"
#include "server/service/tenant.h"

namespace disktune {

// Disks per StreamPoints chunk: 32768 * 3 doubles = 786,432 bytes, under 1 MiB with framing.
inline constexpr int kDisksPerChunk = 32768;
// Surface chunks also carry z: 24576 * 4 doubles = 786,432 bytes.
inline constexpr int kSurfaceDisksPerChunk = 24576;
// Triangles per MeshChunk: at worst 15 bytes of indices and 30 of offsets a triangle (varints of
// 5 bytes), 900,000 bytes, under 1 MiB with the first chunk's figures (about 6 kB).
inline constexpr int kTrianglesPerChunk = 20000;
// Analyze: the largest max_frequency, and the periodogram's work budget N (m + 1) (2 m + 1)
// (complex multiply-adds, measured about 0.5 ns each with AVX2: at most about 30 s). It lets 10^5
// disks reach m = 499 (1.58 sqrt(N), past the MPS peak at 1.1); the default frequency shrinks
// to fit it, an explicit one over it is RESOURCE_EXHAUSTED. The periodogram polls the call, so
// a deadline or a cancel stops it within milliseconds.
inline constexpr int kMaxAnalyzeFrequency = 1024;
inline constexpr double kMaxPeriodogramWork = 5e10;
// Analyze: the most bins of g(r).
inline constexpr int kMaxRdfBins = 100000;

class PackingServiceImpl final : public v1::PackingService::Service {
 public:
  // `options` must be valid (ServerOptions::Validate). Callers are authenticated by
  // `authenticator` (null: an open one, every caller the anonymous tenant with
  // options.tenant_quota); every session belongs to its creator's tenant. Sessions are kept in
  // `durable` (null: in memory only, VolatileStore); RestoreSessions brings back what it holds.
  explicit PackingServiceImpl(const ServerOptions& options,
                              std::shared_ptr<const Authenticator> authenticator = nullptr,
                              std::unique_ptr<DurableStore> durable = nullptr);

  // Restores every session `durable` holds, verified, under its tenant, before the server serves:
  // one line to `log` a session (and why, for one that is damaged: it is kept, shown as
  // STORAGE_STATE_DAMAGED, and refused with DATA_LOSS by every other call). Restored sessions
  // count against their tenant's quotas (they may leave it over them: creates are then refused).
  // Non-OK when the store cannot be read.
  absl::Status RestoreSessions(std::ostream& log);
  // Once the server has stopped (no call left): lets other replicas of a shared store take this
  // one's sessions at once (DurableStore::ReleaseLeases).
  absl::Status ReleaseSessions() { return durable_->ReleaseLeases(); }
  const DurableStore& durable_store() const { return *durable_; }

  grpc::Status CreateSession(grpc::ServerContext* context, const v1::CreateSessionRequest* request,
                             v1::Session* response) override;
  grpc::Status GetSession(grpc::ServerContext* context, const v1::GetSessionRequest* request,
                          v1::Session* response) override;
  grpc::Status ListSessions(grpc::ServerContext* context, const v1::ListSessionsRequest* request,
                            v1::ListSessionsResponse* response) override;
  grpc::Status DeleteSession(grpc::ServerContext* context, const v1::DeleteSessionRequest* request,
                             google::protobuf::Empty* response) override;
  grpc::Status GetStats(grpc::ServerContext* context, const v1::GetStatsRequest* request,
                        v1::PackingStats* response) override;
  grpc::Status StreamPoints(grpc::ServerContext* context, const v1::StreamPointsRequest* request,
                            grpc::ServerWriter<v1::PointsChunk>* writer) override;
  grpc::Status Tune(grpc::ServerContext* context, const v1::TuneRequest* request,
                    grpc::ServerWriter<v1::TuneProgress>* writer) override;
  grpc::Status GetMesh(grpc::ServerContext* context, const v1::GetMeshRequest* request,
                       grpc::ServerWriter<v1::MeshChunk>* writer) override;
  grpc::Status Analyze(grpc::ServerContext* context, const v1::AnalyzeRequest* request,
                       v1::Analysis* response) override;

  // Sessions held now (for monitoring and tests).
  int session_count() const { return store_.size(); }
  // Disks held now by every session (waits for a Tune's slice on each session tuned).
  int64_t disk_count() const { return store_.disk_count(); }
  // Disk changes applied by Tunes since the server started, counted as they report progress.
  int64_t tune_changes() const { return tune_changes_.load(std::memory_order_relaxed); }
  // Bytes of the memory budget reserved now: sessions held and calls in flight, as estimated.
  int64_t memory_in_use() const { return budget_.in_use(); }
  // The budget itself, for an embedding program (or a test) that allocates beside the service.
  MemoryBudget& memory_budget() { return budget_; }

  // Stops every running call at its next check (a few milliseconds) with UNAVAILABLE, and every
  // later one likewise; for a second stop signal while the server drains. Thread-safe.
  void AbortCalls() { aborting_.store(true, std::memory_order_relaxed); }

 private:
  // What every handler does first: the caller's tenant (UNAUTHENTICATED without a valid token),
  // then `body` for it, guarded (handler_guard.h), as a gRPC status.
  grpc::Status Serve(const grpc::ServerContext& context,
                     absl::FunctionRef<absl::Status(const Tenant&)> body) const;

  absl::Status DoCreateSession(grpc::ServerContext* context, const Tenant& tenant,
                               const v1::CreateSessionRequest& request, v1::Session* response);
  // The rest of a create whose domain is a surface (issue 13), from the claimed slot on.
  absl::Status DoCreateSurfaceSession(grpc::ServerContext* context, const Tenant& tenant,
                                      const v1::Session& session, SessionStore::CreateSlot slot,
                                      v1::Session* response);
  // The Session resource of `entry` at its current revision (verifying it if not yet cached).
  absl::Status FillSession(grpc::ServerContext* context, const Tenant& tenant, absl::string_view id,
                           const SessionEntry& entry, v1::Session* out) const;
  absl::Status DoListSessions(grpc::ServerContext* context, const Tenant& tenant,
                              const v1::ListSessionsRequest& request,
                              v1::ListSessionsResponse* response) const;
  absl::Status DoStreamPoints(grpc::ServerContext* context, const Tenant& tenant,
                              const v1::StreamPointsRequest& request,
                              grpc::ServerWriter<v1::PointsChunk>* writer) const;
  absl::Status DoTune(grpc::ServerContext* context, const Tenant& tenant,
                      const v1::TuneRequest& request, grpc::ServerWriter<v1::TuneProgress>* writer);
  // Tune on a surface session, after DoTune's checks, turn and claim (`spec` the session's):
  // non-obtuse (`mesh_options`) or density (`density_options`) tuning.
  absl::Status DoTuneSurface(grpc::ServerContext* context, const Tenant& tenant,
                             const v1::TuneRequest& request,
                             const std::optional<NonObtuseOptions>& mesh_options,
                             const std::optional<TuningOptions>& density_options,
                             const std::shared_ptr<SessionEntry>& entry, const std::string& id,
                             const v1::Session& spec, grpc::ServerWriter<v1::TuneProgress>* writer);
  absl::Status DoGetMesh(grpc::ServerContext* context, const Tenant& tenant,
                         const v1::GetMeshRequest& request,
                         grpc::ServerWriter<v1::MeshChunk>* writer) const;
  // GetMesh on a surface session: its restricted Delaunay triangulation (FAILED_PRECONDITION
  // when the sampling is too coarse for it).
  absl::Status DoGetSurfaceMesh(grpc::ServerContext* context, const Tenant& tenant,
                                const v1::GetMeshRequest& request, const SessionEntry& entry,
                                grpc::ServerWriter<v1::MeshChunk>* writer) const;
  // Analyze on a surface session (issue 13): g(r) with 3D distances and the local psi6 in the
  // tangent planes; no periodogram.
  absl::Status DoAnalyzeSurface(grpc::ServerContext* context, const Tenant& tenant,
                                const v1::AnalyzeRequest& request, const SessionEntry& entry,
                                v1::Analysis* response) const;
  // The mesh's chunks, `first` (with the figures) first, kTrianglesPerChunk triangles each;
  // `offsets` empty unless periodic.
  absl::Status StreamMeshChunks(grpc::ServerContext* context, v1::MeshChunk first,
                                const std::vector<std::array<int32_t, 3>>& triangles,
                                const std::vector<std::array<PeriodOffset, 3>>& offsets,
                                double period, grpc::ServerWriter<v1::MeshChunk>* writer) const;
  absl::Status DoAnalyze(grpc::ServerContext* context, const Tenant& tenant,
                         const v1::AnalyzeRequest& request, v1::Analysis* response) const;
  // The tenant's entry `name` ("sessions/{id}") refers to: INVALID_ARGUMENT or NOT_FOUND (also
  // for another tenant's session, with the same message as for an unknown id), and DATA_LOSS for
  // a damaged one unless `allow_damaged`. On a shared store, the session under this replica's
  // lease, loaded on demand (AcquireSession: UNAVAILABLE while another replica holds it).
  absl::StatusOr<std::shared_ptr<SessionEntry>> Lookup(const Tenant& tenant, absl::string_view name,
                                                       std::string* id = nullptr,
                                                       bool allow_damaged = false) const;

  const ServerOptions options_;
  const std::shared_ptr<const Authenticator> authenticator_;
  // Before store_: the sessions' reservations are released into it when the store goes.
  mutable MemoryBudget budget_;
  // Mutable: on a shared store, readers load the sessions they are asked for (session_lease.h).
  mutable SessionStore store_;
  const std::unique_ptr<DurableStore> durable_;
  // Turns for Tunes when options_.tune_threads > 0.
  std::unique_ptr<std::counting_semaphore<1024>> tune_turns_;
  std::atomic<bool> aborting_{false};
  std::atomic<int64_t> tune_changes_{0};
};

// Analyze's periodogram frequency for `requested` (0: the default) over `disk_count` disks, per
// the limits above: INVALID_ARGUMENT when negative, RESOURCE_EXHAUSTED when over the budget.
absl::StatusOr<int> PeriodogramMaxFrequency(int64_t disk_count, int requested);

// OK when Analyze's spectrum image at `max_frequency` (floats, (2m + 1)^2) fits a message of
// `max_message_bytes`; else RESOURCE_EXHAUSTED naming the largest max_frequency that does.
absl::Status SpectrumImageFits(int max_frequency, int max_message_bytes);

// Sets grpc.health.v1's answer for "" (the whole server) and for "disktune.v1.PackingService":
// SERVING once the server runs, NOT_SERVING from the start of a drain, so that probes and load
// balancers stop sending work. `server` needs the default health service
// (grpc::EnableDefaultHealthCheckService before it was built); without it this does nothing.
void SetServingStatus(grpc::Server& server, bool serving);

// "sessions/{id}" -> id; INVALID_ARGUMENT naming `field` otherwise.
absl::StatusOr<std::string> ParseSessionName(absl::string_view name, absl::string_view field);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_PACKING_SERVICE_IMPL_H_

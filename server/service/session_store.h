// The server's sessions: a thread-safe, in-memory map of (tenant, id) -> entry. Each tenant has
// its own namespace of ids: another tenant's session is not there at all (NOT_FOUND, and an id
// taken by another tenant is free), so that nothing tells one tenant of another's sessions. Each
// entry guards its packing with its own reader/writer lock so reads see one consistent revision
// while later tuning calls write. No protobuf here: the service layer keeps the resource's
// create-time fields as serialized bytes.
#ifndef DISKTUNE_SERVER_SERVICE_SESSION_STORE_H_
#define DISKTUNE_SERVER_SERVICE_SESSION_STORE_H_

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <set>
#include <shared_mutex>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "server/engine/domain/surface_mesh.h"
#include "server/engine/geometry/geometry.h"
#include "server/engine/geometry/geometry3.h"
#include "server/engine/packing/packing.h"
#include "server/engine/packing/packing_stats.h"
#include "server/engine/packing/surface_packing.h"
#include "server/engine/packing/surface_packing_verifier.h"
#include "server/service/memory_budget.h"
#include "server/service/session_journal.h"
#include "server/service/session_mutex.h"
#include "server/service/shared_verification.h"
#include "server/service/tenant.h"

namespace disktune {

// A session on a surface domain (issue 13): the mesh, its packing and their verified figures, one
// immutable value per revision (a Tune sets a new one for each revision it makes); stored whole in
// the durable store.
struct SurfaceSession {
  SurfaceMesh mesh;
  SurfacePacking packing;
  SurfacePackingStats stats;
  double verify_seconds = 0;
};

// The planar packing of an entry that holds none (a damaged or a surface session): empty, and
// never served.
Packing PlaceholderPacking();

class SessionEntry {
 public:
  // The initial centres are copied as the session's reference state. `tenant` is the creator's
  // (Tenant::name; empty on an open server).
  SessionEntry(std::string tenant, std::string spec, Packing packing)
      : tenant_(std::move(tenant)),
        spec_(std::move(spec)),
        packing_(std::move(packing)),
        initial_centers_(packing_.centers()) {}
  // A session restored from the durable store, with its initial centres as stored.
  SessionEntry(std::string tenant, std::string spec, Packing packing,
               std::vector<Point2> initial_centers)
      : tenant_(std::move(tenant)),
        spec_(std::move(spec)),
        packing_(std::move(packing)),
        initial_centers_(std::move(initial_centers)) {}

  // The tenant that owns the session; immutable.
  const std::string& tenant() const { return tenant_; }
  // The create-time fields of the resource (serialized by the service layer); immutable.
  const std::string& spec() const { return spec_; }

  // Guards packing(), revision() and set_revision(); take it shared to read, unique to write.
  SessionMutex& mutex() const { return mu_; }
  const Packing& packing() const { return packing_; }
  Packing& mutable_packing() { return packing_; }
  int64_t revision() const { return revision_; }
  // The reference state (issue 4, Table 3): the centres of the packing at creation, immutable.
  // Costs 16 bytes a disk on top of the packing.
  const std::vector<Point2>& initial_centers() const { return initial_centers_; }
  void set_revision(int64_t revision) { revision_ = revision; }

  // At most one Tune per session: TryStartTuning() claims the session (false when another call
  // holds it), EndTuning() releases it. SessionStore::Erase refuses a claimed session.
  bool TryStartTuning() {
    bool expected = false;
    return tuning_.compare_exchange_strong(expected, true);
  }
  void EndTuning() { tuning_.store(false); }
  bool tuning() const { return tuning_.load(); }
  // Tunes started on this session so far; read and advanced only by the call holding the claim.
  // It seeds each Tune, so the same sequence of Tune requests on the same session gives the same
  // packings (the revision cannot: it counts time slices).
  int64_t tunes_started() const { return tunes_started_; }
  void count_tune_started() { ++tunes_started_; }
  void set_tunes_started(int64_t tunes_started) { tunes_started_ = tunes_started; }

  // How the packing reaches the durable store; used by the creating call, then by the call
  // holding the tuning claim (under the exclusive lock to commit).
  SessionJournal& journal() { return journal_; }
  // Set (at the server's start) when the stored session could not be restored intact: why. Such an
  // entry holds an empty placeholder packing and is never served, only shown and deleted.
  const std::string& damage() const { return damage_; }
  void set_damage(std::string damage) { damage_ = std::move(damage); }

  // Set (by the creating call, before the entry is shared) for a surface session, whose planar
  // packing() is then an empty placeholder; null for planar sessions. Whether it is one never
  // changes; the value does: the call holding the tuning claim replaces it (ReplaceSurface) with
  // each revision, so others read it through SurfaceSnapshot().
  bool is_surface() const { return is_surface_; }
  void set_surface(std::shared_ptr<const SurfaceSession> surface) {
    surface_ = std::move(surface);
    is_surface_ = surface_ != nullptr;
  }
  // The surface session and its revision, one consistent pair taken under the shared lock (the
  // caller must not hold the lock).
  std::pair<std::shared_ptr<const SurfaceSession>, int64_t> SurfaceSnapshot() const {
    const std::shared_lock<SessionMutex> lock(mu_);
    return {surface_, revision_};
  }
  // For the lock's holder (or the tuning claim's, which alone writes it).
  const std::shared_ptr<const SurfaceSession>& surface() const { return surface_; }
  // A surface session's reference state (Table 3 on surfaces): the centres of its packing at
  // creation (revision 1, also after a restart: the store keeps that record), set before the
  // entry is shared, then immutable (read without the lock). 24 bytes a disk.
  const std::vector<Point3>& surface_initial_centres() const { return surface_initial_centres_; }
  void set_surface_initial_centres(std::vector<Point3> centres) {
    surface_initial_centres_ = std::move(centres);
  }
  // Under the exclusive lock, by the call holding the tuning claim: the next revision's session.
  void ReplaceSurface(std::shared_ptr<const SurfaceSession> surface, int64_t revision) {
    surface_ = std::move(surface);
    revision_ = revision;
  }

  // What the session holds (packing, its domain and sizing copies, initial centres, spec), the
  // figure its memory reservation keeps; read under the lock, or by the creating call.
  int64_t MemoryBytes() const;
  // The session's share of the server's memory budget, held as long as the entry lives (readers
  // that still hold a deleted entry keep it counted until they finish).
  void set_memory(MemoryBudget::Reservation memory) { memory_ = std::move(memory); }
  // Re-sizes that share to MemoryBytes() once a Tune has changed the packing; by the call holding
  // the tuning claim, under the lock.
  void UpdateMemory() { memory_.Resize(MemoryBytes()); }

  // The verified figures of its revisions, shared by its readers; readers fill it, hence
  // reachable from a const entry.
  SharedVerification& verification() const { return verification_; }

 private:
  const std::string tenant_;
  const std::string spec_;
  mutable SessionMutex mu_;
  Packing packing_;
  const std::vector<Point2> initial_centers_;
  int64_t revision_ = 1;
  mutable SharedVerification verification_;
  std::atomic<bool> tuning_{false};
  int64_t tunes_started_ = 0;                      // guarded by the tuning claim
  SessionJournal journal_;                         // guarded by the tuning claim
  std::string damage_;                             // set before the entry is shared
  std::shared_ptr<const SurfaceSession> surface_;  // guarded by mu_ once shared
  bool is_surface_ = false;                        // set before the entry is shared
  std::vector<Point3> surface_initial_centres_;    // set before the entry is shared
  MemoryBudget::Reservation memory_;  // set by the creating call, then by the tuning claim holder
};

class SessionStore {
 public:
  explicit SessionStore(int max_sessions) : max_sessions_(max_sessions) {}

  // AIP-122 syntax for caller-chosen ids: [a-z][a-z0-9-]{0,62}.
  static absl::Status ValidateRequestedId(absl::string_view id);
  // Ids that names may carry: caller-chosen ones and the server's 16 hex digits.
  static bool IsWellFormedId(absl::string_view id);

  // A create in flight: from StartCreate until Insert or its destruction it counts against
  // max_sessions (the server's and its tenant's), its id (the requested one, or one the store
  // picks at once, so that the durable store can be given it) is taken in its tenant's
  // namespace, and its estimated disks (ClaimDisks) count against the tenant's
  // max_disks, so that concurrent creates over a limit are refused at once rather than after
  // their work. Move-only.
  class CreateSlot {
   public:
    CreateSlot(CreateSlot&& other) noexcept;
    CreateSlot& operator=(CreateSlot&& other) noexcept;
    CreateSlot(const CreateSlot&) = delete;
    CreateSlot& operator=(const CreateSlot&) = delete;
    ~CreateSlot();

    // The session's id: the requested one, or one the store picked, already taken for it.
    const std::string& id() const { return id_; }

   private:
    friend class SessionStore;
    void Release();
    CreateSlot(SessionStore* store, std::string tenant, std::string id)
        : store_(store), tenant_(std::move(tenant)), id_(std::move(id)) {}
    SessionStore* store_ = nullptr;  // null once inserted or moved from
    std::string tenant_;
    std::string id_;
    int64_t claimed_disks_ = 0;
  };

  // Fails early, before expensive work, the way Insert would: malformed or taken requested id
  // (stored, or requested by a create in flight, of this tenant), or the store or the tenant's
  // quota.max_sessions is full counting the creates in flight. Empty `requested_id` means the
  // server picks one.
  absl::Status CheckInsertable(const Tenant& tenant, absl::string_view requested_id) const;
  // CheckInsertable, and on success a slot that keeps the place until the create is inserted or
  // given up.
  absl::StatusOr<CreateSlot> StartCreate(const Tenant& tenant, absl::string_view requested_id);
  // The tenant's quota.max_disks (0: none) for the slot's create of about `estimated_disks`:
  // RESOURCE_EXHAUSTED when what its sessions hold now, with the claims of its other creates in
  // flight, would go over; else the estimate stays claimed until the slot is inserted or dropped.
  absl::Status ClaimDisks(CreateSlot& slot, const Tenant& tenant, double estimated_disks);
  // The disks the tenant's sessions hold now (each counted under its entry's shared lock).
  int64_t TenantDisks(absl::string_view tenant) const;
  // Stores `entry` under the slot's tenant and id, releasing the slot either way.
  absl::StatusOr<std::string> Insert(CreateSlot slot, std::shared_ptr<SessionEntry> entry);
  // Stores `entry` for `tenant` under `requested_id`, or a fresh random id when empty; returns
  // the id. INVALID_ARGUMENT (malformed), ALREADY_EXISTS (taken), RESOURCE_EXHAUSTED (full).
  absl::StatusOr<std::string> Insert(const Tenant& tenant, absl::string_view requested_id,
                                     std::shared_ptr<SessionEntry> entry);
  // NOT_FOUND when the tenant has no session `id` (whether or not another tenant has one: the
  // message is the same).
  absl::StatusOr<std::shared_ptr<SessionEntry>> Get(absl::string_view tenant,
                                                    absl::string_view id) const;
  // A session restored from the durable store at start, under its stored tenant and id
  // (well-formed), past max_sessions and the tenant's quota if need be: a stored session is never
  // dropped, and it counts against the tenant's quota like any other. ALREADY_EXISTS if held.
  absl::Status Restore(absl::string_view tenant, absl::string_view id,
                       std::shared_ptr<SessionEntry> entry);
  // A session loaded from a shared store (session_lease.h) in place of `held` (null: none was
  // held), past max_sessions like Restore. When another call put a copy in place meanwhile, that
  // copy stays and is returned; else `entry`.
  std::shared_ptr<SessionEntry> Replace(absl::string_view tenant, absl::string_view id,
                                        const std::shared_ptr<SessionEntry>& held,
                                        std::shared_ptr<SessionEntry> entry);
  // Drops `held`, if still in place and not being tuned: another replica holds or deleted the
  // session.
  void Forget(absl::string_view tenant, absl::string_view id,
              const std::shared_ptr<SessionEntry>& held);
  // NOT_FOUND as Get; ABORTED while a Tune holds the session (checked under the store's lock, so
  // a Tune that claims the session and then finds it still stored cannot lose it). `before`, when
  // given, runs under that lock just before the entry goes (deleting the session from the durable
  // store); its error keeps the entry and is returned.
  absl::Status Erase(absl::string_view tenant, absl::string_view id,
                     const std::function<absl::Status()>& before = nullptr);

  struct Page {
    std::vector<std::pair<std::string, std::shared_ptr<SessionEntry>>> entries;
    std::string next_page_token;  // empty on the last page
  };
  // The token that makes List continue after `id` (a page the caller cut short).
  static std::string PageTokenAfter(absl::string_view id);
  // Up to page_size (> 0) of the tenant's entries in id order after the position `page_token`
  // encodes. INVALID_ARGUMENT for a token this store did not issue.
  absl::StatusOr<Page> List(absl::string_view tenant, int page_size,
                            absl::string_view page_token) const;

  // Sessions held, every tenant's.
  int size() const;
  // Disks held, every tenant's (each session counted under its shared lock).
  int64_t disk_count() const;
  // Creates in flight (StartCreate slots not yet inserted nor dropped).
  int pending_creates() const;

 private:
  // (tenant, id).
  using Key = std::pair<std::string, std::string>;
  struct TenantCounts {
    int pending_creates = 0;
    int64_t claimed_disks = 0;
  };

  absl::Status CheckInsertableLocked(const Tenant& tenant, absl::string_view requested_id) const;
  absl::StatusOr<std::string> InsertLocked(const Tenant& tenant, absl::string_view requested_id,
                                           std::shared_ptr<SessionEntry> entry);
  void EndCreateLocked(const CreateSlot& slot);
  int TenantSessionsLocked(const std::string& tenant) const;

  const int max_sessions_;
  mutable std::mutex mu_;
  std::map<Key, std::shared_ptr<SessionEntry>> sessions_;  // guarded by mu_
  std::mt19937_64 id_rng_{std::random_device{}()};         // guarded by mu_
  int pending_creates_ = 0;                                // guarded by mu_
  std::multiset<Key> pending_ids_;  // of the creates in flight; guarded by mu_
  std::map<std::string, TenantCounts, std::less<>> tenant_counts_;  // guarded by mu_
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_SESSION_STORE_H_

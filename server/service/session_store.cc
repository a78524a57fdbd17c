#include "server/service/session_store.h"

#include <algorithm>
#include <cmath>
#include <shared_mutex>
#include <utility>
#include <vector>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/sampling/peak_memory.h"
#include "server/service/status_util.h"

namespace disktune {
namespace {

constexpr size_t kMaxIdLength = 63;
// Marks tokens as ours, so that a random string is not taken for a position.
constexpr absl::string_view kTokenPrefix = "after:";

bool IsIdChar(char c) { return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-'; }

}  // namespace

Packing PlaceholderPacking() {
  const Domain domain = *Domain::PeriodicSquare(1.0);
  return Packing(domain, *SizingFunction::Uniform(0.125)->BindTo(domain));
}

int64_t SessionEntry::MemoryBytes() const {
  int64_t surface = 0;
  if (surface_ != nullptr) {
    const SurfaceMesh& mesh = surface_->mesh;
    surface = static_cast<int64_t>(
        mesh.vertices().capacity() * sizeof(Point3) +
        mesh.triangles().capacity() * (sizeof(MeshTriangle) + sizeof(double)) +
        surface_->packing.centres.capacity() * (sizeof(Point3) + sizeof(int32_t)));
  }
  return static_cast<int64_t>(PackingBytes(packing_)) + surface +
         static_cast<int64_t>(initial_centers_.capacity() * sizeof(Point2) +
                              surface_initial_centres_.capacity() * sizeof(Point3) +
                              spec_.capacity());
}

absl::Status SessionStore::ValidateRequestedId(absl::string_view id) {
  bool ok = !id.empty() && id.size() <= kMaxIdLength && id[0] >= 'a' && id[0] <= 'z';
  for (const char c : id) ok = ok && IsIdChar(c);
  if (!ok) {
    return absl::InvalidArgumentError(absl::StrCat(
        "session_id must match [a-z][a-z0-9-]{0,62} (a lower-case letter, then up to 62 "
        "lower-case letters, digits or hyphens), got \"",
        EscapeForMessage(id, 80), "\""));
  }
  return absl::OkStatus();
}

bool SessionStore::IsWellFormedId(absl::string_view id) {
  if (id.empty() || id.size() > kMaxIdLength || id[0] == '-') return false;
  for (const char c : id) {
    if (!IsIdChar(c)) return false;
  }
  return true;
}

int SessionStore::TenantSessionsLocked(const std::string& tenant) const {
  int count = 0;
  for (auto it = sessions_.lower_bound(Key(tenant, ""));
       it != sessions_.end() && it->first.first == tenant; ++it) {
    ++count;
  }
  return count;
}

absl::Status SessionStore::CheckInsertableLocked(const Tenant& tenant,
                                                 absl::string_view requested_id) const {
  if (!requested_id.empty()) {
    if (absl::Status s = ValidateRequestedId(requested_id); !s.ok()) return s;
    const Key key(tenant.name, std::string(requested_id));
    if (sessions_.find(key) != sessions_.end()) {
      return absl::AlreadyExistsError(
          absl::StrCat("session \"sessions/", requested_id,
                       "\" already exists; choose another session_id or delete it first"));
    }
    if (pending_ids_.find(key) != pending_ids_.end()) {
      return absl::AlreadyExistsError(
          absl::StrCat("session \"sessions/", requested_id,
                       "\" is being created by another call; choose another session_id"));
    }
  }
  const auto counts = tenant_counts_.find(tenant.name);
  const int tenant_pending = counts == tenant_counts_.end() ? 0 : counts->second.pending_creates;
  if (tenant.quota.max_sessions > 0) {
    const int held = TenantSessionsLocked(tenant.name);
    if (held + tenant_pending >= tenant.quota.max_sessions) {
      return absl::ResourceExhaustedError(absl::StrCat(
          "tenant ", tenant.name, " already holds ", held, " sessions and is creating ",
          tenant_pending, ", its quota being max_sessions ", tenant.quota.max_sessions,
          "; delete one first or retry later"));
    }
  }
  const int held = static_cast<int>(sessions_.size());
  if (held + pending_creates_ >= max_sessions_) {
    // Other tenants' counts are theirs: a tenant is told only that the server is full.
    if (!tenant.name.empty()) {
      return absl::ResourceExhaustedError(
          absl::StrCat("this server holds its maximum of ", max_sessions_,
                       " sessions (every tenant's, creates in flight included); retry later"));
    }
    return absl::ResourceExhaustedError(absl::StrCat(
        "this server already holds ", held, " sessions and is creating ", pending_creates_,
        ", its maximum being ", max_sessions_, "; delete one first or retry later"));
  }
  return absl::OkStatus();
}

absl::Status SessionStore::CheckInsertable(const Tenant& tenant,
                                           absl::string_view requested_id) const {
  const std::lock_guard<std::mutex> lock(mu_);
  return CheckInsertableLocked(tenant, requested_id);
}

absl::StatusOr<SessionStore::CreateSlot> SessionStore::StartCreate(const Tenant& tenant,
                                                                   absl::string_view requested_id) {
  const std::lock_guard<std::mutex> lock(mu_);
  if (absl::Status s = CheckInsertableLocked(tenant, requested_id); !s.ok()) return s;
  // A server-chosen id is picked now, so that the session can be stored durably under it before
  // it is inserted.
  Key key(tenant.name, std::string(requested_id));
  while (key.second.empty() || sessions_.find(key) != sessions_.end() ||
         pending_ids_.find(key) != pending_ids_.end()) {
    key.second = absl::StrFormat("%016x", id_rng_());
  }
  ++pending_creates_;
  ++tenant_counts_[tenant.name].pending_creates;
  pending_ids_.emplace(key);
  return CreateSlot(this, std::move(key.first), std::move(key.second));
}

namespace {

// Taken outside the store's lock: a Tune holds an entry's lock for a slice at a time.
int64_t DisksOf(const std::vector<std::shared_ptr<SessionEntry>>& entries) {
  int64_t disks = 0;
  for (const std::shared_ptr<SessionEntry>& entry : entries) {
    const std::shared_lock<SessionMutex> lock(entry->mutex());
    disks += entry->packing().size();
  }
  return disks;
}

}  // namespace

int64_t SessionStore::TenantDisks(absl::string_view tenant) const {
  std::vector<std::shared_ptr<SessionEntry>> entries;
  {
    const std::lock_guard<std::mutex> lock(mu_);
    const std::string name(tenant);
    for (auto it = sessions_.lower_bound(Key(name, ""));
         it != sessions_.end() && it->first.first == name; ++it) {
      entries.push_back(it->second);
    }
  }
  return DisksOf(entries);
}

int64_t SessionStore::disk_count() const {
  std::vector<std::shared_ptr<SessionEntry>> entries;
  {
    const std::lock_guard<std::mutex> lock(mu_);
    entries.reserve(sessions_.size());
    for (const auto& [key, entry] : sessions_) entries.push_back(entry);
  }
  return DisksOf(entries);
}

absl::Status SessionStore::ClaimDisks(CreateSlot& slot, const Tenant& tenant,
                                      double estimated_disks) {
  if (tenant.quota.max_disks <= 0) return absl::OkStatus();
  const int64_t held = TenantDisks(tenant.name);
  const std::lock_guard<std::mutex> lock(mu_);
  TenantCounts& counts = tenant_counts_[tenant.name];
  const double total = static_cast<double>(held + counts.claimed_disks) + estimated_disks;
  if (!(total <= static_cast<double>(tenant.quota.max_disks))) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "the packing would hold about %.0f disks, and tenant %s already holds %d (creates in "
        "flight included), over its quota of max_disks %d; delete sessions or use a larger "
        "radius",
        estimated_disks, tenant.name, held + counts.claimed_disks, tenant.quota.max_disks));
  }
  const auto claim = static_cast<int64_t>(std::ceil(std::max(estimated_disks, 0.0)));
  counts.claimed_disks += claim;
  slot.claimed_disks_ += claim;
  return absl::OkStatus();
}

void SessionStore::EndCreateLocked(const CreateSlot& slot) {
  --pending_creates_;
  const auto counts = tenant_counts_.find(slot.tenant_);
  if (counts != tenant_counts_.end()) {
    --counts->second.pending_creates;
    counts->second.claimed_disks -= slot.claimed_disks_;
    if (counts->second.pending_creates == 0) tenant_counts_.erase(counts);
  }
  pending_ids_.erase(pending_ids_.find(Key(slot.tenant_, slot.id_)));
}

SessionStore::CreateSlot::CreateSlot(CreateSlot&& other) noexcept
    : store_(std::exchange(other.store_, nullptr)),
      tenant_(std::move(other.tenant_)),
      id_(std::move(other.id_)),
      claimed_disks_(std::exchange(other.claimed_disks_, 0)) {}

SessionStore::CreateSlot& SessionStore::CreateSlot::operator=(CreateSlot&& other) noexcept {
  if (this != &other) {
    Release();
    store_ = std::exchange(other.store_, nullptr);
    tenant_ = std::move(other.tenant_);
    id_ = std::move(other.id_);
    claimed_disks_ = std::exchange(other.claimed_disks_, 0);
  }
  return *this;
}

SessionStore::CreateSlot::~CreateSlot() { Release(); }

void SessionStore::CreateSlot::Release() {
  if (store_ == nullptr) return;
  const std::lock_guard<std::mutex> lock(store_->mu_);
  store_->EndCreateLocked(*this);
  store_ = nullptr;
}

absl::StatusOr<std::string> SessionStore::Insert(CreateSlot slot,
                                                 std::shared_ptr<SessionEntry> entry) {
  const std::lock_guard<std::mutex> lock(mu_);
  // The slot's place becomes the session's (or is given up when the insert fails). Its quota
  // checks were made at StartCreate; only the server's limit is checked again (its id was taken
  // for it all along).
  EndCreateLocked(slot);
  slot.store_ = nullptr;
  if (absl::Status s = CheckInsertableLocked(Tenant{slot.tenant_, {}}, ""); !s.ok()) return s;
  Key key(slot.tenant_, slot.id_);
  if (sessions_.find(key) != sessions_.end()) {
    return absl::AlreadyExistsError(
        absl::StrCat("session \"sessions/", slot.id_, "\" already exists"));
  }
  sessions_.emplace(std::move(key), std::move(entry));
  return slot.id_;
}

absl::StatusOr<std::string> SessionStore::Insert(const Tenant& tenant,
                                                 absl::string_view requested_id,
                                                 std::shared_ptr<SessionEntry> entry) {
  const std::lock_guard<std::mutex> lock(mu_);
  return InsertLocked(tenant, requested_id, std::move(entry));
}

absl::StatusOr<std::string> SessionStore::InsertLocked(const Tenant& tenant,
                                                       absl::string_view requested_id,
                                                       std::shared_ptr<SessionEntry> entry) {
  if (absl::Status s = CheckInsertableLocked(tenant, requested_id); !s.ok()) return s;
  Key key(tenant.name, std::string(requested_id));
  while (key.second.empty() || sessions_.find(key) != sessions_.end()) {
    key.second = absl::StrFormat("%016x", id_rng_());
  }
  std::string id = key.second;
  sessions_.emplace(std::move(key), std::move(entry));
  return id;
}

absl::StatusOr<std::shared_ptr<SessionEntry>> SessionStore::Get(absl::string_view tenant,
                                                                absl::string_view id) const {
  const std::lock_guard<std::mutex> lock(mu_);
  const auto it = sessions_.find(Key(tenant, id));
  if (it == sessions_.end()) {
    return absl::NotFoundError(absl::StrCat("session \"sessions/", id, "\" does not exist"));
  }
  return it->second;
}

absl::Status SessionStore::Restore(absl::string_view tenant, absl::string_view id,
                                   std::shared_ptr<SessionEntry> entry) {
  const std::lock_guard<std::mutex> lock(mu_);
  if (!IsWellFormedId(id)) {
    return absl::InvalidArgumentError(
        absl::StrCat("a stored session has a malformed id \"", EscapeForMessage(id, 80), "\""));
  }
  if (!sessions_.emplace(Key(tenant, id), std::move(entry)).second) {
    return absl::AlreadyExistsError(absl::StrCat("session \"sessions/", id, "\" of tenant \"",
                                                 EscapeForMessage(tenant, 80),
                                                 "\" already exists"));
  }
  return absl::OkStatus();
}

std::shared_ptr<SessionEntry> SessionStore::Replace(absl::string_view tenant, absl::string_view id,
                                                    const std::shared_ptr<SessionEntry>& held,
                                                    std::shared_ptr<SessionEntry> entry) {
  const std::lock_guard<std::mutex> lock(mu_);
  // Absent (also when `held` was deleted meanwhile: the next call's lease finds that out): put in.
  const auto [it, absent] = sessions_.try_emplace(Key(tenant, id), nullptr);
  if (absent || it->second == held) it->second = std::move(entry);
  return it->second;
}

void SessionStore::Forget(absl::string_view tenant, absl::string_view id,
                          const std::shared_ptr<SessionEntry>& held) {
  const std::lock_guard<std::mutex> lock(mu_);
  const auto it = sessions_.find(Key(tenant, id));
  if (it != sessions_.end() && it->second == held && !held->tuning()) sessions_.erase(it);
}

absl::Status SessionStore::Erase(absl::string_view tenant, absl::string_view id,
                                 const std::function<absl::Status()>& before) {
  const std::lock_guard<std::mutex> lock(mu_);
  const auto it = sessions_.find(Key(tenant, id));
  if (it == sessions_.end()) {
    return absl::NotFoundError(absl::StrCat("session \"sessions/", id, "\" does not exist"));
  }
  if (it->second->tuning()) {
    return absl::AbortedError(absl::StrCat("session \"sessions/", id,
                                           "\" is being tuned; wait for the Tune call to end or "
                                           "cancel it, then delete"));
  }
  if (before) {
    if (absl::Status s = before(); !s.ok()) return s;
  }
  // In-flight readers keep their shared_ptr; the packing is freed when the last one is done.
  sessions_.erase(it);
  return absl::OkStatus();
}

std::string SessionStore::PageTokenAfter(absl::string_view id) {
  return absl::WebSafeBase64Escape(absl::StrCat(kTokenPrefix, id));
}

absl::StatusOr<SessionStore::Page> SessionStore::List(absl::string_view tenant, int page_size,
                                                      absl::string_view page_token) const {
  std::string after;
  if (!page_token.empty()) {
    std::string decoded;
    if (!absl::WebSafeBase64Unescape(page_token, &decoded) ||
        decoded.substr(0, kTokenPrefix.size()) != kTokenPrefix ||
        !IsWellFormedId(absl::string_view(decoded).substr(kTokenPrefix.size()))) {
      return absl::InvalidArgumentError(
          "page_token is not a token this server issued; pass the next_page_token of the "
          "previous ListSessions response, or empty for the first page");
    }
    after = decoded.substr(kTokenPrefix.size());
  }
  Page page;
  const std::lock_guard<std::mutex> lock(mu_);
  // upper_bound: a token stays valid when its session was deleted meanwhile. The empty id sorts
  // before every other, so it starts the tenant's range.
  const std::string name(tenant);
  auto it = sessions_.upper_bound(Key(name, after));
  if (after.empty()) it = sessions_.lower_bound(Key(name, ""));
  const auto in_tenant = [&] { return it != sessions_.end() && it->first.first == name; };
  for (; in_tenant() && static_cast<int>(page.entries.size()) < page_size; ++it) {
    page.entries.emplace_back(it->first.second, it->second);
  }
  if (in_tenant() && !page.entries.empty()) {
    page.next_page_token = PageTokenAfter(page.entries.back().first);
  }
  return page;
}

int SessionStore::size() const {
  const std::lock_guard<std::mutex> lock(mu_);
  return static_cast<int>(sessions_.size());
}

int SessionStore::pending_creates() const {
  const std::lock_guard<std::mutex> lock(mu_);
  return pending_creates_;
}

}  // namespace disktune

#include "server/service/session_store.h"

#include <utility>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "server/engine/sampling/peak_memory.h"
#include "server/service/status_util.h"

namespace disktune {
namespace {

constexpr size_t kMaxIdLength = 63;
// Marks tokens as ours, so that a random string is not taken for a position.
constexpr absl::string_view kTokenPrefix = "after:";

bool IsIdChar(char c) { return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-'; }

}  // namespace

int64_t SessionEntry::MemoryBytes() const {
  return static_cast<int64_t>(PackingBytes(packing_)) +
         static_cast<int64_t>(initial_centers_.capacity() * sizeof(Point2) + spec_.capacity());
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

absl::Status SessionStore::CheckInsertableLocked(absl::string_view requested_id) const {
  if (!requested_id.empty()) {
    if (absl::Status s = ValidateRequestedId(requested_id); !s.ok()) return s;
    if (sessions_.find(requested_id) != sessions_.end()) {
      return absl::AlreadyExistsError(
          absl::StrCat("session \"sessions/", requested_id,
                       "\" already exists; choose another session_id or delete it first"));
    }
    if (pending_ids_.find(requested_id) != pending_ids_.end()) {
      return absl::AlreadyExistsError(
          absl::StrCat("session \"sessions/", requested_id,
                       "\" is being created by another call; choose another session_id"));
    }
  }
  const int held = static_cast<int>(sessions_.size());
  if (held + pending_creates_ >= max_sessions_) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "this server already holds ", held, " sessions and is creating ", pending_creates_,
        ", its maximum being ", max_sessions_, "; delete one first or retry later"));
  }
  return absl::OkStatus();
}

absl::Status SessionStore::CheckInsertable(absl::string_view requested_id) const {
  const std::lock_guard<std::mutex> lock(mu_);
  return CheckInsertableLocked(requested_id);
}

absl::StatusOr<SessionStore::CreateSlot> SessionStore::StartCreate(absl::string_view requested_id) {
  const std::lock_guard<std::mutex> lock(mu_);
  if (absl::Status s = CheckInsertableLocked(requested_id); !s.ok()) return s;
  // A server-chosen id is picked now, so that the session can be stored durably under it before
  // it is inserted.
  std::string id(requested_id);
  while (id.empty() || sessions_.find(id) != sessions_.end() ||
         pending_ids_.find(id) != pending_ids_.end()) {
    id = absl::StrFormat("%016x", id_rng_());
  }
  ++pending_creates_;
  pending_ids_.emplace(id);
  return CreateSlot(this, std::move(id));
}

void SessionStore::EndCreateLocked(const std::string& id) {
  --pending_creates_;
  pending_ids_.erase(pending_ids_.find(id));
}

SessionStore::CreateSlot::CreateSlot(CreateSlot&& other) noexcept
    : store_(std::exchange(other.store_, nullptr)), id_(std::move(other.id_)) {}

SessionStore::CreateSlot& SessionStore::CreateSlot::operator=(CreateSlot&& other) noexcept {
  if (this != &other) {
    Release();
    store_ = std::exchange(other.store_, nullptr);
    id_ = std::move(other.id_);
  }
  return *this;
}

SessionStore::CreateSlot::~CreateSlot() { Release(); }

void SessionStore::CreateSlot::Release() {
  if (store_ == nullptr) return;
  const std::lock_guard<std::mutex> lock(store_->mu_);
  store_->EndCreateLocked(id_);
  store_ = nullptr;
}

absl::StatusOr<std::string> SessionStore::Insert(CreateSlot slot,
                                                 std::shared_ptr<SessionEntry> entry) {
  const std::lock_guard<std::mutex> lock(mu_);
  // The slot's place becomes the session's (or is given up when the insert fails).
  EndCreateLocked(slot.id_);
  slot.store_ = nullptr;
  if (absl::Status s = CheckInsertableLocked(""); !s.ok()) return s;
  if (sessions_.find(slot.id_) != sessions_.end()) {
    return absl::AlreadyExistsError(
        absl::StrCat("session \"sessions/", slot.id_, "\" already exists"));
  }
  sessions_.emplace(slot.id_, std::move(entry));
  return slot.id_;
}

absl::StatusOr<std::string> SessionStore::Insert(absl::string_view requested_id,
                                                 std::shared_ptr<SessionEntry> entry) {
  const std::lock_guard<std::mutex> lock(mu_);
  return InsertLocked(requested_id, std::move(entry));
}

absl::StatusOr<std::string> SessionStore::InsertLocked(absl::string_view requested_id,
                                                       std::shared_ptr<SessionEntry> entry) {
  if (absl::Status s = CheckInsertableLocked(requested_id); !s.ok()) return s;
  std::string id(requested_id);
  while (id.empty() || sessions_.find(id) != sessions_.end()) {
    id = absl::StrFormat("%016x", id_rng_());
  }
  sessions_.emplace(id, std::move(entry));
  return id;
}

absl::StatusOr<std::shared_ptr<SessionEntry>> SessionStore::Get(absl::string_view id) const {
  const std::lock_guard<std::mutex> lock(mu_);
  const auto it = sessions_.find(id);
  if (it == sessions_.end()) {
    return absl::NotFoundError(absl::StrCat("session \"sessions/", id, "\" does not exist"));
  }
  return it->second;
}

absl::Status SessionStore::Restore(absl::string_view id, std::shared_ptr<SessionEntry> entry) {
  const std::lock_guard<std::mutex> lock(mu_);
  if (!IsWellFormedId(id)) {
    return absl::InvalidArgumentError(
        absl::StrCat("a stored session has a malformed id \"", EscapeForMessage(id, 80), "\""));
  }
  if (!sessions_.emplace(std::string(id), std::move(entry)).second) {
    return absl::AlreadyExistsError(absl::StrCat("session \"sessions/", id, "\" already exists"));
  }
  return absl::OkStatus();
}

absl::Status SessionStore::Erase(absl::string_view id,
                                 const std::function<absl::Status()>& before) {
  const std::lock_guard<std::mutex> lock(mu_);
  const auto it = sessions_.find(id);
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

absl::StatusOr<SessionStore::Page> SessionStore::List(int page_size,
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
  // upper_bound: a token stays valid when its session was deleted meanwhile.
  auto it = after.empty() ? sessions_.begin() : sessions_.upper_bound(after);
  for (; it != sessions_.end() && static_cast<int>(page.entries.size()) < page_size; ++it) {
    page.entries.emplace_back(it->first, it->second);
  }
  if (it != sessions_.end() && !page.entries.empty()) {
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

#include "server/service/session_lease.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "server/engine/base/run_control.h"
#include "server/engine/base/status_macros.h"
#include "server/service/session_recovery.h"

namespace disktune {

absl::StatusOr<std::shared_ptr<SessionEntry>> AcquireSession(SessionStore& sessions,
                                                             DurableStore& durable,
                                                             MemoryBudget& budget,
                                                             absl::string_view tenant,
                                                             absl::string_view id) {
  if (!durable.shared()) return sessions.Get(tenant, id);
  std::shared_ptr<SessionEntry> held;
  if (absl::StatusOr<std::shared_ptr<SessionEntry>> got = sessions.Get(tenant, id); got.ok()) {
    held = *std::move(got);
  }
  const absl::StatusOr<int64_t> epoch = durable.AcquireLease(tenant, id);
  if (absl::IsNotFound(epoch.status())) {
    // Deleted by another replica: this copy is gone too.
    if (held != nullptr) sessions.Forget(tenant, id, held);
    return absl::NotFoundError(absl::StrCat("session \"sessions/", id, "\" does not exist"));
  }
  if (!epoch.ok()) {
    // Another replica holds it: the copy here is stale from now on; its memory goes back.
    if (held != nullptr && absl::IsUnavailable(epoch.status())) sessions.Forget(tenant, id, held);
    return epoch.status();
  }
  if (held != nullptr && held->journal().lease_epoch() == *epoch) return held;
  ASSIGN_OR_RETURN(const StoredSession stored, durable.LoadSession(tenant, id));
  RecoveredSession recovered = RecoverSession(stored, RunControl());
  recovered.entry->journal().set_lease_epoch(*epoch);
  // Counted like a session restored at start: refusing would not free what is loaded.
  recovered.entry->set_memory(budget.Hold(recovered.entry->MemoryBytes(), stored.tenant));
  return sessions.Replace(tenant, id, held, std::move(recovered.entry));
}

}  // namespace disktune

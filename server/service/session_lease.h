// A session as this replica may serve it. On a store that replicas share, a session is served
// only under this replica's lease (DurableStore::AcquireLease): a session not held in memory, or
// held from before another replica had it (its lease epoch changed), is loaded from the store,
// rebuilt and verified (RecoverSession) and put in place of the stale copy; one deleted by another
// replica is dropped. On a store of this process alone, the session held in memory.
#ifndef DISKTUNE_SERVER_SERVICE_SESSION_LEASE_H_
#define DISKTUNE_SERVER_SERVICE_SESSION_LEASE_H_

#include <memory>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "server/service/durable_store.h"
#include "server/service/memory_budget.h"
#include "server/service/session_store.h"

namespace disktune {

// NOT_FOUND when the tenant has no session `id`; UNAVAILABLE while another replica holds it (or
// the store cannot be reached). A session loaded damaged is returned as such (its damage()).
absl::StatusOr<std::shared_ptr<SessionEntry>> AcquireSession(SessionStore& sessions,
                                                             DurableStore& durable,
                                                             MemoryBudget& budget,
                                                             absl::string_view tenant,
                                                             absl::string_view id);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_SESSION_LEASE_H_

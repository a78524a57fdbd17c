// A stored session back in memory at a server's start: its packing rebuilt from its initial
// points or last checkpoint and the change logs after it, checked against the stored digests,
// and verified (conflict-free and maximal) before it is served. A session that fails any of it is
// kept as damaged, with the reason, and never served as if it were whole.
#ifndef DISKTUNE_SERVER_SERVICE_SESSION_RECOVERY_H_
#define DISKTUNE_SERVER_SERVICE_SESSION_RECOVERY_H_

#include <memory>
#include <string>

#include "server/engine/base/run_control.h"
#include "server/service/durable_store.h"
#include "server/service/session_store.h"

namespace disktune {

struct RecoveredSession {
  std::shared_ptr<SessionEntry> entry;  // damaged when entry->damage() is not empty
  int64_t revision = 0;                 // the last stored revision
  double seconds = 0;                   // to rebuild and verify
};

RecoveredSession RecoverSession(const StoredSession& stored, const RunControl& control);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_SESSION_RECOVERY_H_

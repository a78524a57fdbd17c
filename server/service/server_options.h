// Everything the server can be configured with. Only main.cc fills it (from flags); the server
// validates it once at start.
#ifndef DISKTUNE_SERVER_SERVICE_SERVER_OPTIONS_H_
#define DISKTUNE_SERVER_SERVICE_SERVER_OPTIONS_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "server/service/tenant.h"

namespace disktune {

// The share of the machine's (or container's) memory the default budget takes: the rest is
// left to the process itself (gRPC buffers, messages in flight, allocator slack, the code).
inline constexpr double kDefaultMemoryFraction = 0.75;
// The smallest budget accepted: below it not even a small session fits beside the server.
inline constexpr int64_t kMinMaxMemoryBytes = int64_t{16} << 20;

// The memory limit of this process's cgroup (v2 /sys/fs/cgroup/memory.max, else v1
// /sys/fs/cgroup/memory/memory.limit_in_bytes) if one is set, else the physical memory
// (sysconf), as a number of bytes; kDefaultMemoryFraction of it is the default budget.
int64_t MachineMemoryLimitBytes();
int64_t DefaultMaxMemoryBytes();
// disktuned's default data folder: $DISKTUNE_DATA_DIR, else $XDG_STATE_HOME/disktune, else
// $HOME/.local/state/disktune, else ./disktune-data.
std::string DefaultDataDir();
// A cgroup memory file's limit: "max" (v2) or a value near 2^63 (v1's "unlimited") mean none (0);
// -1 when the text is not a number.
int64_t ParseCgroupMemoryLimit(absl::string_view text);

// True for HOST:PORT addresses only this machine can reach: 127.0.0.0/8, [::1], localhost, and
// unix: sockets.
bool IsLoopbackAddress(absl::string_view address);

struct ServerOptions {
  // HOST:PORT to listen on; port 0 picks a free port. 0.0.0.0 only in deployments.
  std::string address = "127.0.0.1:50051";
  // CreateSession refuses packings estimated to hold more disks (RESOURCE_EXHAUSTED).
  int64_t max_disks_per_session = 5'000'000;
  // CreateSession refuses polygons whose boundary work is estimated above this many edge visits
  // (RESOURCE_EXHAUSTED, with the estimate): EstimateMpsBoundaryWork, plus
  // EstimateBoundarySamplingWork for boundary-conforming sessions. The time of a create on a
  // jagged boundary follows it, 0.1 to 0.2 us a visit on a 2-core machine (2026-12), so the
  // default holds a create's boundary work to a few seconds. Sawtooth polygons of 10^6 vertices
  // with teeth smaller than r estimate 1.4 10^6 (1.1 10^7 conforming); of 10^5 teeth 0.3 tall,
  // at r = 0.01, 4.3 10^6 (6.5 10^7 conforming, about 10 s: refused).
  int64_t max_boundary_work_per_session = 20'000'000;
  // Sessions held at once, creates in flight included; further creates are RESOURCE_EXHAUSTED
  // at once, before any work.
  int max_sessions = 64;
  // Largest request or response message, in bytes (a WKT domain travels in one message).
  int max_message_bytes = 64 << 20;
  // Memory the sessions held and the calls in flight may use together, by the engine's estimates
  // of each call's peak; calls that would go over are RESOURCE_EXHAUSTED before they allocate.
  int64_t max_memory_bytes = DefaultMaxMemoryBytes();

  // Where sessions are stored (SQLite, DATA_DIR/sessions.db) so that they survive a restart;
  // empty: in memory only. disktuned's default is DefaultDataDir(); a default-constructed
  // ServerOptions (tests, benchmarks) keeps sessions in memory.
  std::string data_dir;
  // "normal": a stored revision survives a crash of the process, and a power loss or kernel crash
  // may lose the last second or so of them (the write-ahead log is synced at its checkpoints);
  // "always": every revision is synced to the disk before any client is told of it, at the cost
  // of an fsync each (one a Tune slice, at most every 50 ms, and one a create or delete).
  std::string fsync = "normal";
  // A PostgreSQL connection URL (postgresql://USER@HOST:PORT/DB?...) of a store that replicas
  // share (pg_store.h); it replaces data_dir. Sessions are then served under a lease: a replica
  // loads a session when it is asked for it and no other holds it.
  std::string store;
  // How long a lease lasts unrenewed (each Tune slice renews it): how long the sessions of a
  // replica that died stay unavailable at most, and how long a session a replica stopped using
  // waits before another replica may take it.
  double lease_seconds = 10.0;
  // Tunes that run at once on this server, each on one thread (its tile groups too); more wait
  // for a turn within their deadline. 0: no limit (tile groups use every hardware thread).
  int tune_threads = 0;

  // The token file (Authenticator: `TOKEN TENANT [quotas]` lines, reloaded on SIGHUP); empty:
  // every caller is one anonymous tenant, and then only a loopback `address` is accepted unless
  // `allow_unauthenticated`.
  std::string auth_tokens_file;
  bool allow_unauthenticated = false;
  // The quotas of tenants whose token lines give none (and of the anonymous tenant).
  TenantQuota tenant_quota;
  // TLS (PEM files): certificate chain and key together; a client CA asks every client for a
  // certificate it signed (mutual TLS). Empty: plaintext.
  std::string tls_cert_file;
  std::string tls_key_file;
  std::string tls_client_ca_file;
  // HOST:PORT of the Prometheus endpoint (plain HTTP, GET /metrics, no authentication: the
  // figures are the server's, never a tenant's); empty (the default): none.
  std::string metrics_address;

  // On the first stop signal, how long calls in flight may take to finish before the server
  // stops them (UNAVAILABLE) and exits; well inside the 10 s a container runtime waits before
  // SIGKILL (docker/podman stop) and the pod's termination grace period.
  double drain_seconds = 5.0;

  // INVALID_ARGUMENT naming the bad field.
  absl::Status Validate() const;
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_SERVER_OPTIONS_H_

// Everything the server can be configured with. Only main.cc fills it (from flags); the server
// validates it once at start.
#ifndef DISKTUNE_SERVER_SERVICE_SERVER_OPTIONS_H_
#define DISKTUNE_SERVER_SERVICE_SERVER_OPTIONS_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"

namespace disktune {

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
  // Sessions held at once; further creates are RESOURCE_EXHAUSTED.
  int max_sessions = 64;
  // Largest request or response message, in bytes (a WKT domain travels in one message).
  int max_message_bytes = 64 << 20;

  // INVALID_ARGUMENT naming the bad field.
  absl::Status Validate() const;
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_SERVER_OPTIONS_H_

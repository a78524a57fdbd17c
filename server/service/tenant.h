// A tenant: who owns sessions, and what it may hold (its quota). Authenticator maps tokens to
// tenants; the service checks the quota before work and keeps the owner in each session entry.
#ifndef DISKTUNE_SERVER_SERVICE_TENANT_H_
#define DISKTUNE_SERVER_SERVICE_TENANT_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace disktune {

// What one tenant may hold. Zero means no limit of the tenant's own (the server's still apply).
struct TenantQuota {
  // Sessions held at once, creates in flight included.
  int max_sessions = 0;
  // Disks its sessions hold together, by the estimates of creates and tunes before they start.
  int64_t max_disks = 0;
  // Its share of the server's memory budget, in (0, 1].
  double memory_share = 1.0;

  // INVALID_ARGUMENT naming the bad field (`where` says whose quota it is).
  absl::Status Validate(absl::string_view where) const;
  bool operator==(const TenantQuota&) const = default;
};

struct Tenant {
  // Empty for the anonymous tenant of an open server.
  std::string name;
  TenantQuota quota;
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_TENANT_H_

// Who is calling. The token file (disktuned --auth-tokens FILE) maps bearer tokens to tenants and
// their quotas; every PackingService handler asks the Authenticator first, and every session
// belongs to the tenant that created it. Without a file the server is open: every caller is the
// one anonymous tenant (and ServerOptions keeps such a server on loopback unless told otherwise).
//
// The file: one token a line, `TOKEN TENANT [max_sessions=N] [max_disks=N] [memory_share=F]`;
// blank lines and lines starting with # are skipped. Tokens are 16 to 256 printable ASCII
// characters without spaces; tenant names match [a-z0-9][a-z0-9._-]{0,62}. A tenant may have
// several tokens (for rotation); quotas given on one of its lines apply to all of them, and
// conflicting ones are an error. Quotas not given come from the server's defaults
// (--tenant-max-sessions, --tenant-max-disks, --tenant-memory-share).
#ifndef DISKTUNE_SERVER_SERVICE_AUTHENTICATOR_H_
#define DISKTUNE_SERVER_SERVICE_AUTHENTICATOR_H_

#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "grpcpp/support/string_ref.h"
#include "server/service/tenant.h"

namespace disktune {

// Bearer token -> tenant.
using TokenTable = std::map<std::string, std::shared_ptr<const Tenant>, std::less<>>;

// The token file's text; INVALID_ARGUMENT naming the line (never echoing a token).
absl::StatusOr<TokenTable> ParseTokenFile(absl::string_view text, const TenantQuota& defaults);

// Thread-safe: calls authenticate while the main thread reloads the file on SIGHUP.
class Authenticator {
 public:
  using Metadata = std::multimap<grpc::string_ref, grpc::string_ref>;

  // Open until a token file is loaded; `defaults` are the quotas of tenants that give none.
  explicit Authenticator(const TenantQuota& defaults);

  // Reads and parses `path`; on success its tokens replace the current ones (calls in flight
  // keep the tenant they were given), on failure nothing changes.
  absl::Status LoadFile(const std::string& path);
  // LoadFile of the last path loaded (SIGHUP); FAILED_PRECONDITION when none was.
  absl::Status Reload();

  // False until a token file is loaded.
  bool requires_tokens() const;
  int token_count() const;

  // The tenant of a call with this client metadata: the anonymous tenant on an open server, else
  // the tenant of its `authorization: Bearer TOKEN`; UNAUTHENTICATED when that header is missing,
  // malformed or carries an unknown token.
  absl::StatusOr<std::shared_ptr<const Tenant>> Authenticate(const Metadata& metadata) const;

 private:
  const TenantQuota defaults_;
  const std::shared_ptr<const Tenant> anonymous_;
  mutable std::mutex mu_;
  std::string path_;                          // guarded by mu_
  std::shared_ptr<const TokenTable> tokens_;  // guarded by mu_; null while open
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_AUTHENTICATOR_H_

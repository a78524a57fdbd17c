// The server's transport: TLS from PEM files (--tls-cert, --tls-key), mutual TLS when
// --tls-client-ca is given too (clients must present a certificate that CA signed), else
// plaintext. Tokens (Authenticator) say who a caller is either way; TLS keeps them secret on the
// wire.
#ifndef DISKTUNE_SERVER_SERVICE_TRANSPORT_SECURITY_H_
#define DISKTUNE_SERVER_SERVICE_TRANSPORT_SECURITY_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "grpcpp/security/server_credentials.h"
#include "server/service/server_options.h"

namespace disktune {

// The credentials of the listening port; INVALID_ARGUMENT naming the file that cannot be read or
// holds no PEM block.
absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> ServerCredentialsFor(
    const ServerOptions& options);

// A PEM file's text; INVALID_ARGUMENT naming `flag` when unreadable or without a PEM block.
absl::StatusOr<std::string> ReadPemFile(const std::string& path, const std::string& flag);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_TRANSPORT_SECURITY_H_

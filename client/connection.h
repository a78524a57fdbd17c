// The one place where the client talks to disktuned: the channel (plaintext or TLS), the token and
// the deadline every call carries (--token-file or DISKTUNE_TOKEN, --timeout), and how a failure
// is told ("error: CODE_NAME: message" on stderr, exit 1; usage
// mistakes exit 2).
#ifndef DISKTUNE_CLIENT_CONNECTION_H_
#define DISKTUNE_CLIENT_CONNECTION_H_

#include <memory>
#include <string>

#include "disktune/v1/packing_service.grpc.pb.h"
#include "grpcpp/grpcpp.h"

namespace disktune::cli {

inline constexpr int kExitRpcFailure = 1;
inline constexpr int kExitUsage = 2;
// The shell's code for a command stopped by SIGINT.
inline constexpr int kExitInterrupted = 130;

// A usage mistake found after parsing (bad number, unreadable file, ...): main prints
// "error: usage: <message>" and exits kExitUsage.
struct UsageError {
  std::string message;
};

// "INVALID_ARGUMENT" and so on, as grpc::StatusCode spells them.
const char* CodeName(grpc::StatusCode code);

// Prints "error: CODE_NAME: message" to stderr; returns kExitRpcFailure. `server` adds a hint
// when the server cannot be reached at all (UNAVAILABLE).
int Fail(const grpc::Status& status, const std::string& server = "");

// "sessions/ID" from "sessions/ID" or "ID".
std::string SessionName(const std::string& name_or_id);

// The request metadata that carries the id of the session a call names, CreateSession included,
// so that a proxy in front of several replicas keeps a session's calls on one of them
// (deploy/proxy/). Routing only: any replica answers correctly for any session.
inline constexpr char kSessionMetadataKey[] = "x-disktune-session";

// "ID" from "sessions/ID" (anything else as it is: the server judges it).
std::string SessionIdOfName(const std::string& name);

// The id of the session `request` names: CreateSession's session_id, the id of every other
// request's name, or "" for a request that names none (ListSessions).
template <typename Request>
std::string SessionIdOf(const Request& request) {
  if constexpr (requires { request.session_id(); }) {
    return request.session_id();
  } else if constexpr (requires { request.name(); }) {
    return SessionIdOfName(request.name());
  } else {
    return "";
  }
}

// A session id for a create without --id, made by the client so that the create itself can be
// routed (kSessionMetadataKey) like the calls that follow it: "s-" and 16 random hex digits,
// within the API's [a-z][a-z0-9-]{0,62}.
std::string NewClientSessionId();

// The environment variable that holds the token when --token-file is not given.
inline constexpr char kTokenEnvironmentVariable[] = "DISKTUNE_TOKEN";

// How the client proves what it talks to, and who it is.
struct ConnectionSecurity {
  // TLS; the CA that signed the server's certificate (PEM; empty: the system's roots) and, for
  // mutual TLS, the client's certificate chain and key (PEM).
  bool tls = false;
  std::string ca_pem;
  std::string cert_pem;
  std::string key_pem;
  // Sent as "authorization: Bearer TOKEN" on every call when not empty.
  std::string token;
};

// The files of --tls-ca, --tls-cert, --tls-key (TLS when `tls` or any is given) and the token of
// --token-file (its first line), else of $DISKTUNE_TOKEN; UsageError when a file cannot be read
// or a certificate comes without its key.
ConnectionSecurity LoadConnectionSecurity(bool tls, const std::string& ca_file,
                                          const std::string& cert_file, const std::string& key_file,
                                          const std::string& token_file);

class Client {
 public:
  // Nothing is sent until the first call.
  Client(const std::string& server, double timeout_seconds,
         const ConnectionSecurity& security = {});

  // Sets the deadline, the same relative one for every call, the token, and the session id
  // (kSessionMetadataKey) when the call names one.
  void Prepare(grpc::ClientContext* context, const std::string& session_id = "") const;
  // The token and the session id only, for a call with a deadline of its own.
  void Authorize(grpc::ClientContext* context, const std::string& session_id = "") const;

  // One unary call of PackingService under the deadline.
  template <typename Request, typename Response>
  grpc::Status Call(grpc::Status (disktune::v1::PackingService::Stub::*method)(grpc::ClientContext*,
                                                                               const Request&,
                                                                               Response*),
                    const Request& request, Response* response) {
    grpc::ClientContext context;
    Prepare(&context, SessionIdOf(request));
    return (stub_.get()->*method)(&context, request, response);
  }

  // Fail with this client's server in the hint.
  int Fail(const grpc::Status& status) const { return cli::Fail(status, server_); }

  disktune::v1::PackingService::Stub& stub() { return *stub_; }
  const std::shared_ptr<grpc::Channel>& channel() const { return channel_; }
  const std::string& server() const { return server_; }

 private:
  std::string server_;
  double timeout_;
  std::string token_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<disktune::v1::PackingService::Stub> stub_;
};

}  // namespace disktune::cli

#endif  // DISKTUNE_CLIENT_CONNECTION_H_

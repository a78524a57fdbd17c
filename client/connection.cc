#include "client/connection.h"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>

#include "absl/strings/ascii.h"

namespace disktune::cli {

const char* CodeName(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return "OK";
    case grpc::StatusCode::CANCELLED:
      return "CANCELLED";
    case grpc::StatusCode::UNKNOWN:
      return "UNKNOWN";
    case grpc::StatusCode::INVALID_ARGUMENT:
      return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND:
      return "NOT_FOUND";
    case grpc::StatusCode::ALREADY_EXISTS:
      return "ALREADY_EXISTS";
    case grpc::StatusCode::PERMISSION_DENIED:
      return "PERMISSION_DENIED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION:
      return "FAILED_PRECONDITION";
    case grpc::StatusCode::ABORTED:
      return "ABORTED";
    case grpc::StatusCode::OUT_OF_RANGE:
      return "OUT_OF_RANGE";
    case grpc::StatusCode::UNIMPLEMENTED:
      return "UNIMPLEMENTED";
    case grpc::StatusCode::INTERNAL:
      return "INTERNAL";
    case grpc::StatusCode::UNAVAILABLE:
      return "UNAVAILABLE";
    case grpc::StatusCode::DATA_LOSS:
      return "DATA_LOSS";
    case grpc::StatusCode::UNAUTHENTICATED:
      return "UNAUTHENTICATED";
    default:
      return "UNKNOWN";
  }
}

int Fail(const grpc::Status& status, const std::string& server) {
  std::cerr << "error: " << CodeName(status.error_code()) << ": " << status.error_message();
  if (status.error_code() == grpc::StatusCode::UNAVAILABLE && !server.empty()) {
    std::cerr << " (is disktuned running at " << server << "? start it with deploy/serve.sh or "
              << "pass --server HOST:PORT)";
  }
  std::cerr << "\n";
  return kExitRpcFailure;
}

std::string SessionName(const std::string& name_or_id) {
  return name_or_id.rfind("sessions/", 0) == 0 ? name_or_id : "sessions/" + name_or_id;
}

std::string SessionIdOfName(const std::string& name) {
  return name.rfind("sessions/", 0) == 0 ? name.substr(9) : name;
}

std::string NewClientSessionId() {
  std::random_device device;
  const uint64_t bits = (static_cast<uint64_t>(device()) << 32) ^ device();
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(bits));
  return std::string("s-") + hex;
}

namespace {

// The whole file; UsageError naming the flag when it cannot be read.
std::string ReadFileFor(const std::string& flag, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in.is_open()) throw UsageError{flag + " " + path + ": cannot be read"};
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

ConnectionSecurity LoadConnectionSecurity(bool tls, const std::string& ca_file,
                                          const std::string& cert_file, const std::string& key_file,
                                          const std::string& token_file) {
  ConnectionSecurity security;
  if (cert_file.empty() != key_file.empty()) {
    throw UsageError{"--tls-cert and --tls-key go together (mutual TLS needs both)"};
  }
  security.tls = tls || !ca_file.empty() || !cert_file.empty();
  if (!ca_file.empty()) security.ca_pem = ReadFileFor("--tls-ca", ca_file);
  if (!cert_file.empty()) {
    security.cert_pem = ReadFileFor("--tls-cert", cert_file);
    security.key_pem = ReadFileFor("--tls-key", key_file);
  }
  if (!token_file.empty()) {
    const std::string text = ReadFileFor("--token-file", token_file);
    security.token = std::string(absl::StripAsciiWhitespace(text.substr(0, text.find('\n'))));
    if (security.token.empty()) throw UsageError{"--token-file " + token_file + " is empty"};
  } else if (const char* token = std::getenv(kTokenEnvironmentVariable); token != nullptr) {
    security.token = std::string(absl::StripAsciiWhitespace(token));
  }
  return security;
}

Client::Client(const std::string& server, double timeout_seconds,
               const ConnectionSecurity& security)
    : server_(server), timeout_(timeout_seconds), token_(security.token) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(256 << 20);
  args.SetMaxSendMessageSize(256 << 20);
  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
  if (security.tls) {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = security.ca_pem;
    ssl.pem_cert_chain = security.cert_pem;
    ssl.pem_private_key = security.key_pem;
    credentials = grpc::SslCredentials(ssl);
  }
  channel_ = grpc::CreateCustomChannel(server, credentials, args);
  stub_ = disktune::v1::PackingService::NewStub(channel_);
}

void Client::Prepare(grpc::ClientContext* context, const std::string& session_id) const {
  context->set_deadline(std::chrono::system_clock::now() +
                        std::chrono::duration_cast<std::chrono::system_clock::duration>(
                            std::chrono::duration<double>(timeout_)));
  Authorize(context, session_id);
}

void Client::Authorize(grpc::ClientContext* context, const std::string& session_id) const {
  if (!token_.empty()) context->AddMetadata("authorization", "Bearer " + token_);
  // gRPC refuses a call whose metadata value has bytes outside printable ASCII: such an id is
  // malformed anyway, and the server says so; it just goes unrouted.
  const bool printable =
      std::all_of(session_id.begin(), session_id.end(), [](char c) { return c > ' ' && c <= '~'; });
  if (!session_id.empty() && printable) {
    context->AddMetadata(kSessionMetadataKey, session_id);
  }
}

}  // namespace disktune::cli

#include "server/service/reflection_guard.h"

#include <string>

#include "absl/strings/match.h"
#include "absl/strings/string_view.h"
#include "grpcpp/support/byte_buffer.h"
#include "grpcpp/support/slice.h"
#include "grpcpp/support/status.h"

namespace disktune {
namespace {

using grpc::experimental::InterceptionHookPoints;

// Varint and length-delimited protobuf fields, enough to write one message by hand: the
// reflection protos are not installed with Debian's gRPC, so there is no generated type.
void AppendVarint(uint64_t value, std::string* out) {
  while (value >= 0x80) {
    out->push_back(static_cast<char>(value | 0x80));
    value >>= 7;
  }
  out->push_back(static_cast<char>(value));
}

void AppendBytes(int field, absl::string_view bytes, std::string* out) {
  AppendVarint(static_cast<uint64_t>(field) << 3 | 2, out);
  AppendVarint(bytes.size(), out);
  out->append(bytes.data(), bytes.size());
}

// grpc.reflection.v1alpha.ServerReflectionResponse { error_response (7): ErrorResponse {
// error_code (1): UNAUTHENTICATED, error_message (2) } }.
std::string UnauthenticatedReflectionResponse(absl::string_view message) {
  std::string error;
  AppendVarint(1 << 3 | 0, &error);
  AppendVarint(static_cast<uint64_t>(grpc::StatusCode::UNAUTHENTICATED), &error);
  AppendBytes(2, message, &error);
  std::string response;
  AppendBytes(7, error, &response);
  return response;
}

class ReflectionGuard final : public grpc::experimental::Interceptor {
 public:
  explicit ReflectionGuard(const Authenticator* authenticator) : authenticator_(authenticator) {}

  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(InterceptionHookPoints::POST_RECV_INITIAL_METADATA)) {
      const absl::StatusOr<std::shared_ptr<const Tenant>> tenant =
          authenticator_->Authenticate(*methods->GetRecvInitialMetadata());
      if (!tenant.ok()) refusal_ = std::string(tenant.status().message());
    }
    if (!refusal_.empty()) {
      if (methods->QueryInterceptionHookPoint(InterceptionHookPoints::PRE_SEND_MESSAGE)) {
        // Serializes the service's answer first, then replaces it.
        grpc::ByteBuffer* buffer = methods->GetSerializedSendMessage();
        const std::string bytes = UnauthenticatedReflectionResponse(refusal_);
        const grpc::Slice slice(bytes);
        *buffer = grpc::ByteBuffer(&slice, 1);
      }
      if (methods->QueryInterceptionHookPoint(InterceptionHookPoints::PRE_SEND_STATUS)) {
        methods->ModifySendStatus(grpc::Status(grpc::StatusCode::UNAUTHENTICATED, refusal_));
      }
    }
    methods->Proceed();
  }

 private:
  const Authenticator* const authenticator_;
  std::string refusal_;  // non-empty: the caller is not authenticated
};

}  // namespace

grpc::experimental::Interceptor* ReflectionGuardFactory::CreateServerInterceptor(
    grpc::experimental::ServerRpcInfo* info) {
  if (!absl::StartsWith(info->method(), "/grpc.reflection.")) return nullptr;
  return new ReflectionGuard(authenticator_);
}

}  // namespace disktune

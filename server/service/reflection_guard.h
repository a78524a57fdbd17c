// Server reflection for authenticated callers only. The reflection service is gRPC's own (its
// plugin), so its handler cannot ask the Authenticator first as ours do: this server interceptor
// does it for calls to grpc.reflection.*, and for a caller without a valid token replaces every
// answer with an error_response (nothing about the API is sent) and the call's status with
// UNAUTHENTICATED. Health (grpc.health.v1) and every other service pass untouched.
#ifndef DISKTUNE_SERVER_SERVICE_REFLECTION_GUARD_H_
#define DISKTUNE_SERVER_SERVICE_REFLECTION_GUARD_H_

#include <memory>

#include "grpcpp/support/server_interceptor.h"
#include "server/service/authenticator.h"

namespace disktune {

class ReflectionGuardFactory final : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  // `authenticator` must outlive the server.
  explicit ReflectionGuardFactory(const Authenticator* authenticator)
      : authenticator_(authenticator) {}

  grpc::experimental::Interceptor* CreateServerInterceptor(
      grpc::experimental::ServerRpcInfo* info) override;

 private:
  const Authenticator* const authenticator_;
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_REFLECTION_GUARD_H_

// `disktune health`: the grpc.health.v1 Check of the server (the container's HEALTHCHECK);
// exit 0 only when it is SERVING.
#include <iostream>
#include <memory>

#include "client/commands/commands.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace disktune::cli {
namespace {

namespace health = grpc::health::v1;

class HealthCommand final : public Command {
 public:
  explicit HealthCommand(CLI::App* app)
      : Command(app->add_subcommand("health", "grpc.health.v1 Check of the server")) {}

  int Run(Client& client, const GlobalOptions&) override {
    const std::unique_ptr<health::Health::Stub> stub = health::Health::NewStub(client.channel());
    grpc::ClientContext context;
    client.Prepare(&context);
    health::HealthCheckRequest request;
    health::HealthCheckResponse response;
    const grpc::Status status = stub->Check(&context, request, &response);
    if (!status.ok()) return client.Fail(status);
    std::cout << health::HealthCheckResponse::ServingStatus_Name(response.status()) << "\n";
    return response.status() == health::HealthCheckResponse::SERVING ? 0 : kExitRpcFailure;
  }
};

}  // namespace

std::unique_ptr<Command> AddHealthCommand(CLI::App* app) {
  return std::make_unique<HealthCommand>(app);
}

}  // namespace disktune::cli

// `disktune delete NAME`.
#include <iostream>
#include <memory>
#include <string>

#include "client/commands/commands.h"

namespace disktune::cli {
namespace {

namespace v1 = disktune::v1;

class DeleteCommand final : public Command {
 public:
  explicit DeleteCommand(CLI::App* app)
      : Command(app->add_subcommand("delete", "delete a session")) {
    AddNameArgument(subcommand(), &name_);
  }

  int Run(Client& client, const GlobalOptions& global) override {
    v1::DeleteSessionRequest request;
    request.set_name(SessionName(name_));
    google::protobuf::Empty response;
    const grpc::Status status =
        client.Call(&v1::PackingService::Stub::DeleteSession, request, &response);
    if (!status.ok()) return client.Fail(status);
    std::cout << (global.json ? "{}\n" : "deleted " + request.name() + "\n");
    return 0;
  }

 private:
  std::string name_;
};

}  // namespace

std::unique_ptr<Command> AddDeleteCommand(CLI::App* app) {
  return std::make_unique<DeleteCommand>(app);
}

}  // namespace disktune::cli

// `get` and `stats`: one unary read of a session by name, printed as JSON (--json) or as text.
// The two differ only in the call and the printer, so they share this one handler.
#ifndef DISKTUNE_CLIENT_COMMANDS_SHOW_COMMAND_H_
#define DISKTUNE_CLIENT_COMMANDS_SHOW_COMMAND_H_

#include <iostream>
#include <string>

#include "CLI/CLI.hpp"
#include "client/command.h"
#include "client/output.h"

namespace disktune::cli {

template <typename Request, typename Response>
class ShowCommand final : public Command {
 public:
  using Method = grpc::Status (disktune::v1::PackingService::Stub::*)(grpc::ClientContext*,
                                                                      const Request&, Response*);
  using Printer = void (*)(const Response&);

  ShowCommand(CLI::App* app, const char* verb, const char* description, Method method,
              Printer print)
      : Command(app->add_subcommand(verb, description)), method_(method), print_(print) {
    AddNameArgument(subcommand(), &name_);
  }

  int Run(Client& client, const GlobalOptions& global) override {
    Request request;
    request.set_name(SessionName(name_));
    Response response;
    const grpc::Status status = client.Call(method_, request, &response);
    if (!status.ok()) return client.Fail(status);
    if (global.json) {
      std::cout << ToJson(response);
    } else {
      print_(response);
    }
    return 0;
  }

 private:
  const Method method_;
  const Printer print_;
  std::string name_;
};

}  // namespace disktune::cli

#endif  // DISKTUNE_CLIENT_COMMANDS_SHOW_COMMAND_H_

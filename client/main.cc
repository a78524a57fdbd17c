// disktune: the command-line client of disktuned. main only parses and dispatches: each
// subcommand adds its own flags and runs from its own file in client/commands/. Every call
// carries a deadline (--timeout); a failed call prints "error: <CODE_NAME>: <message>" to stderr
// and exits 1; usage errors exit 2.
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "CLI/CLI.hpp"
#include "client/command.h"
#include "client/commands/commands.h"
#include "client/connection.h"
#include "client/interrupt_watcher.h"
#include "client/sizing_spec.h"

int main(int argc, char** argv) {
  namespace cli = disktune::cli;
  CLI::App app{
      "disktune: client of the disktuned packing server.\n"
      "Session names may be given as sessions/ID or ID. On failure prints\n"
      "\"error: <CODE_NAME>: <message>\" to stderr; exit 1 for a failed call, 2 for usage."};
  app.footer(std::string("Sizing (disktune create):\n") + cli::kSizingHelp);
  app.require_subcommand(1);
  app.fallthrough();  // global flags may come after the command, too
  cli::GlobalOptions global;
  app.add_option("--server", global.server, "HOST:PORT of disktuned")->capture_default_str();
  CLI::Option* const timeout =
      app.add_option("--timeout", global.timeout_seconds, "deadline of every call, in seconds")
          ->capture_default_str()
          ->check(CLI::Range(0.001, 86400.0));
  app.add_flag("--json", global.json, "print results as JSON (protobuf's JSON mapping)");
  app.add_flag("--tls", global.tls, "TLS with the system's root certificates");
  app.add_option("--tls-ca", global.tls_ca_file,
                 "TLS: the CA certificate (PEM) that signed the server's");
  app.add_option("--tls-cert", global.tls_cert_file,
                 "mutual TLS: this client's certificate chain (PEM)");
  app.add_option("--tls-key", global.tls_key_file, "mutual TLS: this client's private key (PEM)");
  app.add_option("--token-file", global.token_file,
                 std::string("file whose first line is the bearer token (default: $") +
                     cli::kTokenEnvironmentVariable + ")");

  // In the order of `disktune --help`.
  std::vector<std::unique_ptr<cli::Command>> commands;
  for (auto* add : {cli::AddCreateCommand, cli::AddGetCommand, cli::AddListCommand,
                    cli::AddDeleteCommand, cli::AddStatsCommand, cli::AddPointsCommand,
                    cli::AddExportCommand, cli::AddMeshCommand, cli::AddAnalyzeCommand,
                    cli::AddRenderCommand, cli::AddHealthCommand, cli::AddTuneCommand}) {
    commands.push_back(add(&app));
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    std::string what = e.what();
    if (what == "A subcommand is required") {
      what =
          "give one command: create, get, list, delete, stats, points, tune, mesh, analyze, "
          "render or health";
    }
    std::cerr << "error: usage: " << what << " (see disktune --help)\n";
    return cli::kExitUsage;
  }

  for (const std::unique_ptr<cli::Command>& command : commands) {
    if (!command->chosen()) continue;
    try {
      if (timeout->count() == 0) global.timeout_seconds = command->default_timeout_seconds();
      // Before the channel starts gRPC's threads, so that they all inherit the mask and only the
      // command's watcher thread takes SIGINT.
      if (command->watches_interrupts()) cli::InterruptWatcher::BlockInterrupts();
      cli::Client client(
          global.server, global.timeout_seconds,
          cli::LoadConnectionSecurity(global.tls, global.tls_ca_file, global.tls_cert_file,
                                      global.tls_key_file, global.token_file));
      return command->Run(client, global);
    } catch (const cli::UsageError& e) {
      std::cerr << "error: usage: " << e.message << "\n";
      return cli::kExitUsage;
    }
  }
  return cli::kExitUsage;
}

// A subcommand of `disktune`: it adds its own flags to its own CLI11 subcommand and runs when
// chosen; main only parses and dispatches (as git's builtin/, kubectl and gh keep one file a
// verb).
#ifndef DISKTUNE_CLIENT_COMMAND_H_
#define DISKTUNE_CLIENT_COMMAND_H_

#include <string>

#include "CLI/CLI.hpp"
#include "client/connection.h"

namespace disktune::cli {

// The deadline of every call unless --timeout is given or the command has its own default.
inline constexpr double kDefaultTimeoutSeconds = 60;

// The flags every command takes (before or after its name).
struct GlobalOptions {
  std::string server = "127.0.0.1:50051";
  double timeout_seconds = kDefaultTimeoutSeconds;
  bool json = false;
  // TLS (--tls, --tls-ca, --tls-cert, --tls-key) and the token (--token-file, else
  // $DISKTUNE_TOKEN): see LoadConnectionSecurity.
  bool tls = false;
  std::string tls_ca_file;
  std::string tls_cert_file;
  std::string tls_key_file;
  std::string token_file;
};

class Command {
 public:
  // `subcommand` belongs to main's CLI::App, which outlives the command.
  explicit Command(CLI::App* subcommand) : subcommand_(subcommand) {}
  Command(const Command&) = delete;
  Command& operator=(const Command&) = delete;
  virtual ~Command() = default;

  // True when the command line chose this command.
  bool chosen() const { return subcommand_->parsed(); }

  // The deadline when --timeout is not given: longer for the calls that run long.
  virtual double default_timeout_seconds() const { return kDefaultTimeoutSeconds; }

  // True when the command takes Ctrl-C itself (main blocks SIGINT before any thread starts).
  virtual bool watches_interrupts() const { return false; }

  // The exit code; may throw UsageError (exit 2).
  virtual int Run(Client& client, const GlobalOptions& global) = 0;

 protected:
  CLI::App* subcommand() const { return subcommand_; }

 private:
  CLI::App* const subcommand_;
};

// The required positional NAME (sessions/ID or ID) of the commands on one session.
inline void AddNameArgument(CLI::App* subcommand, std::string* name) {
  subcommand->add_option("NAME", *name, "sessions/ID or ID")->required();
}

}  // namespace disktune::cli

#endif  // DISKTUNE_CLIENT_COMMAND_H_

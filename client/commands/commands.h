// The subcommands of `disktune`, one source file each beside this header (as git's builtin.h
// declares every builtin/*.c). Each adds its subcommand and the subcommand's own flags to `app`,
// in the order `disktune --help` lists them.
#ifndef DISKTUNE_CLIENT_COMMANDS_COMMANDS_H_
#define DISKTUNE_CLIENT_COMMANDS_COMMANDS_H_

#include <memory>

#include "CLI/CLI.hpp"
#include "client/command.h"

namespace disktune::cli {

std::unique_ptr<Command> AddCreateCommand(CLI::App* app);   // sample a packing
std::unique_ptr<Command> AddGetCommand(CLI::App* app);      // a session
std::unique_ptr<Command> AddListCommand(CLI::App* app);     // the sessions
std::unique_ptr<Command> AddDeleteCommand(CLI::App* app);   // a session
std::unique_ptr<Command> AddStatsCommand(CLI::App* app);    // the verified figures
std::unique_ptr<Command> AddPointsCommand(CLI::App* app);   // the disks as CSV
std::unique_ptr<Command> AddExportCommand(CLI::App* app);   // fibre RVE files
std::unique_ptr<Command> AddMeshCommand(CLI::App* app);     // mesh figures and files
std::unique_ptr<Command> AddAnalyzeCommand(CLI::App* app);  // spectrum, |psi6|, g(r)
std::unique_ptr<Command> AddRenderCommand(CLI::App* app);   // pictures
std::unique_ptr<Command> AddHealthCommand(CLI::App* app);   // grpc.health.v1
std::unique_ptr<Command> AddTuneCommand(CLI::App* app);     // the density to a target

}  // namespace disktune::cli

#endif  // DISKTUNE_CLIENT_COMMANDS_COMMANDS_H_

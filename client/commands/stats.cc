// `disktune stats NAME`: the session's verified figures (conflict-free, maximal, density).
#include <memory>

#include "client/commands/commands.h"
#include "client/commands/show_command.h"
#include "client/output.h"

namespace disktune::cli {

std::unique_ptr<Command> AddStatsCommand(CLI::App* app) {
  namespace v1 = disktune::v1;
  return std::make_unique<ShowCommand<v1::GetStatsRequest, v1::PackingStats>>(
      app, "stats", "show a session's verified figures", &v1::PackingService::Stub::GetStats,
      &PrintStats);
}

}  // namespace disktune::cli

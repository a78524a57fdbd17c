// `disktune list`: a table of the sessions, a page at a time or all of them (--all).
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <utility>

#include "client/commands/commands.h"
#include "client/output.h"

namespace disktune::cli {
namespace {

namespace v1 = disktune::v1;

// The sizing in a few words, for the table.
std::string SizingKind(const v1::Sizing& s) {
  switch (s.kind_case()) {
    case v1::Sizing::kUniform:
      return Format("uniform r %.6g", s.uniform().radius());
    case v1::Sizing::kLinear:
      return Format("linear r in [%.6g, %.6g]", s.linear().r_min(), s.linear().r_max());
    case v1::Sizing::kRadial:
      return Format("radial r in [%.6g, %.6g]", s.radial().r_min(), s.radial().r_max());
    case v1::Sizing::kGrid:
      return Format("grid %d x %d", s.grid().nx(), s.grid().ny());
    case v1::Sizing::kPerVertex: {
      const auto& radii = s.per_vertex().radii();
      if (radii.empty()) return std::string("per vertex");
      return Format("per vertex r in [%.6g, %.6g]", *std::min_element(radii.begin(), radii.end()),
                    *std::max_element(radii.begin(), radii.end()));
    }
    default:
      return "(none)";
  }
}

void PrintTable(const v1::ListSessionsResponse& list) {
  if (list.sessions().empty()) {
    std::printf("no sessions\n");
  } else {
    std::printf("%-28s %10s %8s %4s %-13s %-7s %s\n", "NAME", "DISKS", "DENSITY", "REV",
                "CONFLICT-FREE", "MAXIMAL", "DOMAIN / SIZING");
  }
  for (const v1::Session& s : list.sessions()) {
    std::printf("%-28s %10lld %8.4f %4lld %-13s %-7s %s / %s\n", s.name().c_str(),
                static_cast<long long>(s.stats().disk_count()), s.stats().density(),
                static_cast<long long>(s.revision()), s.stats().conflict_free() ? "yes" : "NO",
                s.stats().maximal() ? "yes" : "NO", DomainSummary(s.domain()).c_str(),
                SizingKind(s.sizing()).c_str());
  }
  if (!list.next_page_token().empty()) {
    std::printf("more: disktune list --page-token %s (or --all)\n", list.next_page_token().c_str());
  }
}

class ListCommand final : public Command {
 public:
  explicit ListCommand(CLI::App* app) : Command(app->add_subcommand("list", "list sessions")) {
    subcommand()->add_option("--page-size", page_size_,
                             "sessions a page (server default 50, max 1000)");
    subcommand()->add_option("--page-token", page_token_, "next_page_token of a previous list");
    subcommand()->add_flag("--all", all_, "follow next_page_token to the last page");
  }

  int Run(Client& client, const GlobalOptions& global) override {
    v1::ListSessionsResponse merged;
    std::string token = page_token_;
    do {
      v1::ListSessionsRequest request;
      request.set_page_size(page_size_);
      request.set_page_token(token);
      v1::ListSessionsResponse response;
      const grpc::Status status =
          client.Call(&v1::PackingService::Stub::ListSessions, request, &response);
      if (!status.ok()) return client.Fail(status);
      for (v1::Session& s : *response.mutable_sessions()) *merged.add_sessions() = std::move(s);
      token = response.next_page_token();
      merged.set_next_page_token(token);
    } while (all_ && !token.empty());
    if (global.json) {
      std::cout << ToJson(merged);
    } else {
      PrintTable(merged);
    }
    return 0;
  }

 private:
  int page_size_ = 0;
  std::string page_token_;
  bool all_ = false;
};

}  // namespace

std::unique_ptr<Command> AddListCommand(CLI::App* app) {
  return std::make_unique<ListCommand>(app);
}

}  // namespace disktune::cli

// `disktune get NAME`: the session's domain, sizing, seed and verified figures.
#include <algorithm>
#include <memory>
#include <string>

#include "client/commands/commands.h"
#include "client/commands/show_command.h"
#include "client/output.h"
#include "google/protobuf/util/time_util.h"

namespace disktune::cli {
namespace {

namespace v1 = disktune::v1;

std::string SizingSummary(const v1::Sizing& s) {
  switch (s.kind_case()) {
    case v1::Sizing::kUniform:
      return Format("uniform, radius %.9g", s.uniform().radius());
    case v1::Sizing::kLinear: {
      const v1::LinearSizing& l = s.linear();
      return Format("linear, r0 %.9g at (%.9g, %.9g), gradient (%.9g, %.9g), r in [%.9g, %.9g]",
                    l.r0(), l.origin_x(), l.origin_y(), l.gradient_x(), l.gradient_y(), l.r_min(),
                    l.r_max());
    }
    case v1::Sizing::kRadial: {
      const v1::RadialSizing& r = s.radial();
      return Format("radial, r %.9g at (%.9g, %.9g), slope %.9g, r in [%.9g, %.9g]", r.r_center(),
                    r.center_x(), r.center_y(), r.slope(), r.r_min(), r.r_max());
    }
    case v1::Sizing::kGrid:
      return Format("grid, %d x %d nodes", s.grid().nx(), s.grid().ny());
    case v1::Sizing::kPerVertex: {
      const auto& radii = s.per_vertex().radii();
      if (radii.empty()) return "per vertex, no radius";
      return Format("per vertex (%d radii), r in [%.9g, %.9g]", radii.size(),
                    *std::min_element(radii.begin(), radii.end()),
                    *std::max_element(radii.begin(), radii.end()));
    }
    default:
      return "(none)";
  }
}

void PrintSession(const v1::Session& s) {
  PrintField("name", s.name());
  PrintField("domain", DomainSummary(s.domain()));
  PrintField("sizing", SizingSummary(s.sizing()));
  PrintField("seed", std::to_string(s.seed()));
  if (s.boundary_conforming()) {
    PrintField(
        "boundary",
        Format("conforming, %lld pinned disks%s", static_cast<long long>(s.pinned_disk_count()),
               s.boundary_max_subsegment() > 0
                   ? Format(", sub-segments of at most %g r", s.boundary_max_subsegment()).c_str()
                   : ""));
  }
  PrintField("created", google::protobuf::util::TimeUtil::ToString(s.create_time()));
  PrintField("generated in", Format("%.3f s", s.generate_seconds()));
  PrintStats(s.stats());
}

}  // namespace

std::unique_ptr<Command> AddGetCommand(CLI::App* app) {
  return std::make_unique<ShowCommand<v1::GetSessionRequest, v1::Session>>(
      app, "get", "show a session", &v1::PackingService::Stub::GetSession, &PrintSession);
}

}  // namespace disktune::cli

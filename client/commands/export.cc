// `disktune export NAME --out FILE`: a torus session's fibres as a periodic RVE: CSV, the Gmsh
// .geo, a .msh meshed by gmsh, or an Abaqus .inp (client/fibre_export.h).
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "client/commands/commands.h"
#include "client/fibre_export.h"
#include "client/output.h"
#include "client/points_stream.h"

namespace disktune::cli {
namespace {

namespace v1 = disktune::v1;

class ExportCommand final : public Command {
 public:
  explicit ExportCommand(CLI::App* app)
      : Command(app->add_subcommand("export", "write a torus session's fibres as a periodic RVE")) {
    CLI::App* c = subcommand();
    AddNameArgument(c, &name_);
    c->add_option("--out", out_, "FILE.csv | FILE.geo | FILE.msh | FILE.inp")->required();
    c->add_option("--elements-per-fibre", options_.elements_per_fibre,
                  "mesh elements along a fibre's circumference (default 64)")
        ->check(CLI::Range(8, 4096));
    c->footer(
        "Fibres are the disks of radius R (a fibre session's fibre radius, else r / 2) at the\n"
        "session's centres, in the periodic square.\n"
        "  .csv  x,y,fibre_radius, 17 significant digits\n"
        "  .geo  Gmsh geometry: the square with every fibre (those the border cuts in pieces on\n"
        "        each side), periodic border curves, physical surfaces MATRIX, FIBRES, FIBRE_k\n"
        "  .msh  meshed by the gmsh command (ASCII MSH 4.1, with $Periodic); FILE.geo beside it\n"
        "  .inp  Abaqus: CPE3 elements in the sets MATRIX, FIBRES and FIBRE_k, and the periodic\n"
        "        node pairs as ordered node sets PBC_LEFT/PBC_RIGHT, PBC_BOTTOM/PBC_TOP and the\n"
        "        corners; FILE.geo and FILE.msh beside it\n"
        "A mesh needs a gap between fibres (a fibre session with --min-gap > 0). The .geo window\n"
        "may be shifted (mod L) from the session's square so that no fibre grazes the border;\n"
        "its header says by how much. The deadline is 60 s unless --timeout is given (gmsh's\n"
        "own time is not counted).\n"
        "Example:\n"
        "  disktune export rve --out rve.inp\n");
  }

  int Run(Client& client, const GlobalOptions&) override {
    const std::string name = SessionName(name_);
    v1::GetSessionRequest request;
    request.set_name(name);
    v1::Session session;
    grpc::Status status = client.Call(&v1::PackingService::Stub::GetSession, request, &session);
    if (!status.ok()) return client.Fail(status);
    if (!session.domain().has_periodic_square()) {
      return client.Fail(
          grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                       "an RVE export needs a torus session; " + name + " is a polygon"));
    }
    if (!session.has_fibre() && !session.sizing().has_uniform()) {
      return client.Fail(grpc::Status(
          grpc::StatusCode::FAILED_PRECONDITION,
          "an RVE export needs fibres of one radius; " + name + " has a variable sizing"));
    }
    const double side = session.domain().periodic_square().side();
    const double fibre_radius = session.has_fibre() ? session.fibre().fibre_radius()
                                                    : session.sizing().uniform().radius() / 2;
    const double gap = session.has_fibre() ? session.fibre().min_gap() : 0;
    std::vector<double> xy;
    int64_t revision = -1;
    status = FetchCenters(client, name, &xy, &revision);
    if (!status.ok()) return client.Fail(status);
    options_.title = Format("%s at revision %lld", name.c_str(), static_cast<long long>(revision));
    const absl::StatusOr<FibreExport> exported =
        ExportFibreRve(xy, side, fibre_radius, gap, out_, options_);
    if (!exported.ok()) {
      return client.Fail(grpc::Status(static_cast<grpc::StatusCode>(exported.status().code()),
                                      std::string(exported.status().message())));
    }
    for (const std::string& file : exported->files) std::cout << file << "\n";
    std::cerr << Format("wrote %zu fibres of radius %.9g (revision %lld)", xy.size() / 2,
                        fibre_radius, static_cast<long long>(revision));
    if (exported->rve.fibre_count > 0) {
      std::cerr << Format("; window shifted by (%.9g, %.9g), border margin %.3f R",
                          exported->rve.shift_x, exported->rve.shift_y,
                          exported->rve.border_margin);
    }
    std::cerr << "\n";
    return 0;
  }

 private:
  std::string name_;
  std::string out_;
  FibreRveOptions options_;
};

}  // namespace

std::unique_ptr<Command> AddExportCommand(CLI::App* app) {
  return std::make_unique<ExportCommand>(app);
}

}  // namespace disktune::cli

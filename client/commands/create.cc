// `disktune create`: samples a packing into a new session; the name on stdout (for scripts), a
// one-line verdict on stderr.
#include <iostream>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "client/args.h"
#include "client/commands/commands.h"
#include "client/mesh_reader.h"
#include "client/output.h"
#include "client/sizing_spec.h"
#include "client/spinner.h"

namespace disktune::cli {
namespace {

namespace v1 = disktune::v1;

std::string CreatedSummary(const v1::Session& s) {
  const v1::PackingStats& st = s.stats();
  const std::string pinned =
      s.boundary_conforming()
          ? Format(" (%lld pinned on the boundary)", static_cast<long long>(s.pinned_disk_count()))
          : "";
  return Format(
      "created %s: %lld disks%s, density %.4f, %s, %s (seed %llu; sampled in %.2f s, "
      "verified in %.2f s)",
      s.name().c_str(), static_cast<long long>(st.disk_count()), pinned.c_str(), st.density(),
      st.conflict_free() ? "conflict-free" : "NOT conflict-free",
      st.maximal() ? "maximal" : "NOT maximal", static_cast<unsigned long long>(s.seed()),
      s.generate_seconds(), st.verify_seconds());
}

class CreateCommand final : public Command {
 public:
  explicit CreateCommand(CLI::App* app)
      : Command(app->add_subcommand("create", "sample a packing into a new session")) {
    CLI::App* c = subcommand();
    c->add_option("--domain", domain_kind_, "domain kind: torus (with --side)")
        ->check(CLI::IsMember({"torus"}));
    c->add_option("--side", side_text_, "torus side length");
    c->add_option("--domain-wkt", wkt_file_,
                  "polygon domain: a file holding WKT POLYGON or "
                  "MULTIPOLYGON (outer ring, then holes)");
    c->add_option("--domain-mesh", mesh_file_,
                  "surface domain: a triangle mesh in OFF, OBJ or PLY (ASCII or binary "
                  "little-endian), by its extension; polygons are split into triangles");
    c->add_option("--radius", radius_text_, "uniform sizing: the disk radius R");
    c->add_option("--vertex-radii", vertex_radii_file_,
                  "with --domain-mesh, variable sizing: a text file of one radius per mesh vertex "
                  "(in the mesh's order, whitespace-separated, # comments), interpolated over "
                  "each triangle; 1-Lipschitz along the surface; instead of --radius");
    c->add_option("--sizing", sizing_spec_,
                  "variable sizing: linear:ox,oy,r0,gx,gy,rmin,rmax | "
                  "radial:cx,cy,rc,slope,rmin,rmax | grid:FILE (see below)");
    c->footer(std::string("Sizing:\n") + kSizingHelp +
              "\nPrints the session name on stdout and a one-line verdict on stderr.\n"
              "Examples:\n"
              "  disktune create --domain torus --side 1 --radius 0.01 --seed 7\n"
              "  disktune create --domain-wkt shape.wkt --radius 0.02\n"
              "  disktune create --domain-mesh bunny.off --radius 0.002\n"
              "  disktune create --domain-mesh bunny.off --vertex-radii bunny-radii.txt\n"
              "  disktune create --domain torus --side 1 --fibre-radius 0.0125 --min-gap 0.000625\n"
              "  disktune create --domain-wkt shape.wkt --radius 0.02 --conform-boundary\n"
              "  disktune create --domain-wkt shape.wkt --radius 0.02 --conform-boundary "
              "--max-subsegment 1.414\n"
              "  disktune create --domain torus --side 1 --sizing "
              "radial:0.5,0.5,0.005,0.05,0.005,0.02\n");
    c->add_option("--fibre-radius", fibre_radius_text_,
                  "a fibre session (torus only): fibres of radius R at the centres, r = 2 R + "
                  "gap; instead of --radius");
    c->add_option("--min-gap", min_gap_text_,
                  "with --fibre-radius: the minimum gap g >= 0 between fibres (default 0)");
    c->add_option("--seed", seed_, "random seed (the server picks one when unset)");
    c->add_option("--id", id_,
                  "session id, [a-z][a-z0-9-]{0,62} (default: s- and 16 random hex digits, made "
                  "here so that a proxy can route the create; see README \"Scaling out\")");
    c->add_flag("--conform-boundary", conform_boundary_,
                "polygon domains: pin disks at every vertex and along every edge first, so "
                "that tuning keeps them and `mesh` conforms to the boundary");
    c->add_option("--max-subsegment", max_subsegment_text_,
                  "with --conform-boundary: no boundary sub-segment (between pinned disks) "
                  "longer than this many radii, in [1.02, 2] (the edges with a longer one are "
                  "sampled again); about 1.414 before `tune --non-obtuse`");
  }

  int Run(Client& client, const GlobalOptions& global) override {
    v1::CreateSessionRequest request;
    // A client-made id when none is given, so that the create is routed like the later calls.
    request.set_session_id(id_.empty() ? NewClientSessionId() : id_);
    v1::Session* session = request.mutable_session();
    const size_t mesh_vertices = SetDomain(session->mutable_domain());
    const bool fibre = !fibre_radius_text_.empty();
    const bool per_vertex = !vertex_radii_file_.empty();
    if ((radius_text_.empty() ? 0 : 1) + (sizing_spec_.empty() ? 0 : 1) + (fibre ? 1 : 0) +
            (per_vertex ? 1 : 0) !=
        1) {
      throw UsageError{
          "give exactly one of --radius R (uniform), --sizing SPEC, --vertex-radii FILE or "
          "--fibre-radius R"};
    }
    if (per_vertex && mesh_file_.empty()) {
      throw UsageError{"--vertex-radii needs a surface domain (--domain-mesh FILE)"};
    }
    if (!min_gap_text_.empty() && !fibre) throw UsageError{"--min-gap needs --fibre-radius"};
    if (fibre) {
      session->mutable_fibre()->set_fibre_radius(ParseDouble(fibre_radius_text_, "--fibre-radius"));
      if (!min_gap_text_.empty()) {
        session->mutable_fibre()->set_min_gap(ParseDouble(min_gap_text_, "--min-gap"));
      }
    } else if (!radius_text_.empty()) {
      session->mutable_sizing()->mutable_uniform()->set_radius(
          ParseDouble(radius_text_, "--radius"));
    } else if (per_vertex) {
      absl::StatusOr<std::vector<double>> radii =
          ReadVertexRadiiFile(vertex_radii_file_, mesh_vertices);
      if (!radii.ok()) throw UsageError{std::string(radii.status().message())};
      session->mutable_sizing()->mutable_per_vertex()->mutable_radii()->Add(radii->begin(),
                                                                            radii->end());
    } else {
      *session->mutable_sizing() = ParseSizing(sizing_spec_);
    }
    if (seed_.has_value()) session->set_seed(*seed_);
    session->set_boundary_conforming(conform_boundary_);
    if (!max_subsegment_text_.empty()) {
      if (!conform_boundary_) throw UsageError{"--max-subsegment needs --conform-boundary"};
      session->set_boundary_max_subsegment(ParseDouble(max_subsegment_text_, "--max-subsegment"));
    }
    v1::Session response;
    grpc::Status status;
    {
      const Spinner spinner("sampling and verifying");
      status = client.Call(&v1::PackingService::Stub::CreateSession, request, &response);
    }
    if (!status.ok()) return client.Fail(status);
    if (global.json) {
      std::cout << ToJson(response);
    } else {
      std::cout << response.name() << "\n";
      std::cerr << CreatedSummary(response) << "\n";
    }
    return 0;
  }

 private:
  // The mesh's vertex count for a surface domain, else 0.
  size_t SetDomain(v1::Domain* domain) const {
    if ((wkt_file_.empty() ? 0 : 1) + (domain_kind_.empty() ? 0 : 1) +
            (mesh_file_.empty() ? 0 : 1) >
        1) {
      throw UsageError{
          "give one domain: --domain torus --side L, --domain-wkt FILE or --domain-mesh FILE"};
    }
    if (!mesh_file_.empty()) {
      absl::StatusOr<MeshData> mesh = ReadMeshFile(mesh_file_);
      if (!mesh.ok()) throw UsageError{std::string(mesh.status().message())};
      v1::SurfaceMesh* surface = domain->mutable_surface_mesh();
      surface->mutable_vertex_coordinates()->Add(mesh->coordinates.begin(),
                                                 mesh->coordinates.end());
      surface->mutable_triangle_indices()->Add(mesh->indices.begin(), mesh->indices.end());
      return mesh->coordinates.size() / 3;
    } else if (!wkt_file_.empty()) {
      std::string wkt = ReadFile(wkt_file_);
      if (!IsUtf8(wkt)) throw UsageError{"the WKT file \"" + wkt_file_ + "\" is not UTF-8 text"};
      domain->mutable_polygon()->set_wkt(std::move(wkt));
    } else if (domain_kind_ == "torus") {
      if (side_text_.empty()) throw UsageError{"--domain torus needs --side L"};
      domain->mutable_periodic_square()->set_side(ParseDouble(side_text_, "--side"));
    } else {
      throw UsageError{
          "give a domain: --domain torus --side L, --domain-wkt FILE or --domain-mesh FILE"};
    }
    return 0;
  }

  std::string domain_kind_, side_text_, wkt_file_, mesh_file_, radius_text_, sizing_spec_, id_;
  std::string fibre_radius_text_, min_gap_text_, max_subsegment_text_, vertex_radii_file_;
  std::optional<uint64_t> seed_;
  bool conform_boundary_ = false;
};

}  // namespace

std::unique_ptr<Command> AddCreateCommand(CLI::App* app) {
  return std::make_unique<CreateCommand>(app);
}

}  // namespace disktune::cli

// `disktune mesh NAME [--out FILE]`: the Delaunay mesh's quality figures and, with --out, the
// mesh as OBJ, OFF, PLY or VTK (the torus unwrapped).
#include <iostream>
#include <memory>
#include <string>

#include "client/commands/commands.h"
#include "client/mesh_export.h"
#include "client/mesh_stream.h"
#include "client/output.h"

namespace disktune::cli {
namespace {

namespace v1 = disktune::v1;

void PrintHistogramLine(const char* label, const v1::Histogram& h, double scale) {
  // The occupied range, so a reader sees where the values lie.
  int lo = -1, hi = -1;
  for (int i = 0; i < h.counts_size(); ++i) {
    if (h.counts(i) == 0) continue;
    if (lo < 0) lo = i;
    hi = i;
  }
  if (lo < 0) {
    PrintField(label, "empty");
    return;
  }
  const double width = (h.hi() - h.lo()) / h.counts_size();
  PrintField(label, Format("occupied bins [%.4g, %.4g) of %d over [%.4g, %.4g)",
                           (h.lo() + lo * width) * scale, (h.lo() + (hi + 1) * width) * scale,
                           h.counts_size(), h.lo() * scale, h.hi() * scale));
}

void PrintMeshFigures(const v1::MeshChunk& header) {
  const v1::MeshQuality& q = header.quality();
  PrintField("revision", std::to_string(header.revision()));
  PrintField("mesh", Format("%lld vertices, %lld triangles, %lld edges (%lld on the boundary)%s",
                            static_cast<long long>(q.vertex_count()),
                            static_cast<long long>(q.triangle_count()),
                            static_cast<long long>(q.edge_count()),
                            static_cast<long long>(q.boundary_edge_count()),
                            header.period() > 0 ? ", periodic" : ""));
  PrintField("angles", Format("min %.4f deg, max %.4f deg, mean smallest %.4f deg",
                              q.min_angle_deg(), q.max_angle_deg(), q.mean_min_angle_deg()));
  PrintField("obtuse triangles",
             Format("%lld (%.3f %%)", static_cast<long long>(q.obtuse_count()),
                    q.triangle_count() > 0 ? 100.0 * q.obtuse_count() / q.triangle_count() : 0));
  PrintField("edge lengths",
             Format("min %.6g, max %.6g, mean %.6g; L_min %.4f", q.min_edge_length(),
                    q.max_edge_length(), q.mean_edge_length(), q.l_min()));
  PrintHistogramLine("angle histogram", q.angle_histogram(), 1);
  PrintHistogramLine("edge histogram", q.edge_length_histogram(), q.edge_length_unit());
  PrintField("Voronoi aspect",
             Format("mean %.4f, max %.4f over %lld cells", q.mean_voronoi_aspect(),
                    q.max_voronoi_aspect(), static_cast<long long>(q.voronoi_cell_count())));
  const v1::ReferenceComparison& r = header.reference();
  PrintField("vs initial",
             Format("vertices %lld -> %lld (%+.3f %%); Hausdorff %.4f %%, RMS "
                    "%.4f %% of the diagonal",
                    static_cast<long long>(r.initial_vertex_count()),
                    static_cast<long long>(r.vertex_count()), r.vertex_count_change_percent(),
                    r.hausdorff_percent(), r.rms_percent()));
}

class MeshCommand final : public Command {
 public:
  explicit MeshCommand(CLI::App* app)
      : Command(app->add_subcommand(
            "mesh",
            "show a session's Delaunay mesh quality figures and optionally write the mesh")) {
    AddNameArgument(subcommand(), &name_);
    subcommand()->add_option("--out", out_path_,
                             "mesh file: .obj, .off, .ply (ASCII) or .vtk (legacy VTK POLYDATA)");
    subcommand()->footer(
        "Prints the mesh's angles, obtuse triangles, edge lengths (L_min = shortest / longest),\n"
        "histogram ranges, Voronoi aspect ratios and the comparison with the session's initial\n"
        "packing (vertex-count change, Hausdorff and RMS distance as % of the bounding-box\n"
        "diagonal); --json prints the first MeshChunk (figures, no triangles). On the torus the\n"
        "written file is planar: triangles across the square use shifted copies of their\n"
        "vertices, appended after the session's disks.\n"
        "Examples:\n"
        "  disktune mesh my-session\n"
        "  disktune mesh my-session --out mesh.vtk\n");
  }

  int Run(Client& client, const GlobalOptions& global) override {
    const std::string name = SessionName(name_);
    MeshFormat format = MeshFormat::kObj;
    if (!out_path_.empty() && !MeshFormatForPath(out_path_, &format)) {
      throw UsageError{"--out must name a .obj, .off, .ply or .vtk file, got \"" + out_path_ +
                       "\""};
    }
    SessionMesh mesh;
    // The file's vertices come from StreamPoints, of the mesh's revision.
    const grpc::Status status = out_path_.empty() ? FetchMesh(client, name, &mesh)
                                                  : FetchMeshAndCenters(client, name, &mesh);
    if (!status.ok()) return client.Fail(status);
    if (!out_path_.empty()) {
      const int exit_code = WriteMeshFile(client, mesh, format);
      if (exit_code != 0) return exit_code;
    }
    if (global.json) {
      std::cout << ToJson(mesh.header);
    } else {
      PrintMeshFigures(mesh.header);
    }
    return 0;
  }

 private:
  int WriteMeshFile(Client& client, const SessionMesh& mesh, MeshFormat format) const {
    PlanarMesh planar;
    if (static_cast<int64_t>(mesh.xy.size() / 2) != mesh.header.vertex_count() ||
        !UnwrapMesh(mesh.xy, mesh.triangles, mesh.offsets, mesh.header.period(), &planar)) {
      return client.Fail(
          grpc::Status(grpc::StatusCode::DATA_LOSS,
                       "the mesh's indices or offsets do not match the session's points"));
    }
    planar.z = mesh.z;  // a surface session's (the torus unwraps planar meshes only)
    WriteFile(out_path_, [&](std::ostream& out) { WriteMesh(planar, format, out); });
    std::cerr << "wrote " << planar.vertex_count() << " vertices and " << planar.triangle_count()
              << " triangles to " << out_path_
              << (mesh.header.period() > 0 ? " (torus unwrapped: shifted copies of the vertices "
                                             "of triangles across the square)\n"
                                           : "\n");
    return 0;
  }

  std::string name_;
  std::string out_path_;
};

}  // namespace

std::unique_ptr<Command> AddMeshCommand(CLI::App* app) {
  return std::make_unique<MeshCommand>(app);
}

}  // namespace disktune::cli

// `disktune render NAME --what W --out FILE.svg|FILE.png`: one picture of a session through
// cairo (client/render.h): the packing, the mesh with its obtuse triangles red, the angle
// histogram, or the Analyze plots and spectrum image.
#include "client/render.h"

#include <array>
#include <cmath>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "client/analyze_call.h"
#include "client/commands/commands.h"
#include "client/mesh_stream.h"
#include "client/output.h"
#include "client/points_stream.h"

namespace disktune::cli {
namespace {

namespace v1 = disktune::v1;

// The domain outline of the session (torus square or the WKT's rings); none for a surface
// session (*surface set).
grpc::Status FetchOutline(Client& client, const std::string& name, Outline* outline,
                          bool* surface) {
  v1::GetSessionRequest request;
  request.set_name(name);
  v1::Session session;
  const grpc::Status status = client.Call(&v1::PackingService::Stub::GetSession, request, &session);
  if (!status.ok()) return status;
  *outline = Outline();
  *surface = session.domain().has_surface_mesh();
  if (*surface) return grpc::Status::OK;
  if (session.domain().has_periodic_square()) {
    outline->torus_side = session.domain().periodic_square().side();
  } else if (!ReadOutlineWkt(session.domain().polygon().wkt(), outline).ok()) {
    return grpc::Status(grpc::StatusCode::DATA_LOSS,
                        "the session's domain WKT has no ring the client can read");
  }
  return grpc::Status::OK;
}

// One picture: the error of a failed call in *status, or whether cairo drew it (else *error).
struct Drawn {
  grpc::Status status;
  bool ok = false;
  std::string error;
};

// `packing` and `mesh`: the session's disks or triangles in its outline.
// On a surface session: `mesh` as a shaded orthographic view along `view`.
Drawn DrawGeometry(Client& client, const std::string& name, const std::string& what,
                   const std::array<double, 3>& view, const Canvas& canvas) {
  Drawn drawn;
  Outline outline;
  bool surface = false;
  drawn.status = FetchOutline(client, name, &outline, &surface);
  if (!drawn.status.ok()) return drawn;
  if (surface) {
    if (what != "mesh") {
      drawn.status = grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                                  "a surface session is drawn as --what mesh (a shaded view of "
                                  "its restricted Delaunay mesh), not --what " +
                                      what);
      return drawn;
    }
    SessionMesh mesh;
    drawn.status = FetchMeshAndCenters(client, name, &mesh);
    if (!drawn.status.ok()) return drawn;
    if (mesh.z.size() != mesh.xy.size() / 2) {
      drawn.status = grpc::Status(grpc::StatusCode::DATA_LOSS,
                                  "the surface session's points came without their z");
      return drawn;
    }
    std::vector<double> xyz;
    xyz.reserve(3 * mesh.z.size());
    for (size_t i = 0; i < mesh.z.size(); ++i) {
      xyz.insert(xyz.end(), {mesh.xy[2 * i], mesh.xy[2 * i + 1], mesh.z[i]});
    }
    drawn.ok = RenderSurfaceMesh(xyz, mesh.triangles, view, canvas, &drawn.error);
    return drawn;
  }
  if (what == "packing") {
    std::vector<double> xy, radii;
    int64_t revision = -1;
    drawn.status = FetchCenters(client, name, &xy, &revision, &radii);
    if (drawn.status.ok()) drawn.ok = RenderPacking(outline, xy, radii, canvas, &drawn.error);
    return drawn;
  }
  // As `mesh --out`: the triangles and the points must come from one revision.
  SessionMesh mesh;
  drawn.status = FetchMeshAndCenters(client, name, &mesh);
  if (drawn.status.ok()) {
    drawn.ok = RenderMesh(outline, mesh.xy, mesh.triangles, mesh.offsets, mesh.header.period(),
                          canvas, &drawn.error);
  }
  return drawn;
}

Drawn DrawAngles(Client& client, const std::string& name, const Canvas& canvas) {
  Drawn drawn;
  SessionMesh mesh;
  drawn.status = FetchMesh(client, name, &mesh);
  if (!drawn.status.ok()) return drawn;
  const v1::MeshQuality& q = mesh.header.quality();
  const v1::Histogram& h = q.angle_histogram();
  const std::vector<int64_t> counts(h.counts().begin(), h.counts().end());
  const std::string title =
      Format("triangle angles: min %.2f, max %.2f deg; %lld obtuse of %lld triangles",
             q.min_angle_deg(), q.max_angle_deg(), static_cast<long long>(q.obtuse_count()),
             static_cast<long long>(q.triangle_count()));
  drawn.ok = RenderHistogram({title, "angle (degrees)", "angles"}, h.lo(), h.hi(), counts, canvas,
                             &drawn.error);
  return drawn;
}

// `power`, `anisotropy` and `spectrum` from an Analysis that has the periodogram.
bool DrawSpectrum(const v1::Analysis& analysis, const std::string& what, const Canvas& canvas,
                  std::string* error) {
  const double nan = std::nan("");
  const long long disks = static_cast<long long>(analysis.disk_count());
  const std::vector<double> x(analysis.frequency().begin(), analysis.frequency().end());
  if (what == "power") {
    const std::vector<double> y(analysis.power().begin(), analysis.power().end());
    return RenderLinePlot({Format("radial power, %lld disks (peak %.3f at %.3f)", disks,
                                  analysis.peak_power(), analysis.peak_frequency()),
                           "frequency / sqrt(N)", "power"},
                          x, y, 1.0, canvas, error);
  }
  if (what == "anisotropy") {
    std::vector<double> y(analysis.anisotropy_db().begin(), analysis.anisotropy_db().end());
    for (double& v : y) {
      if (v <= -99) v = nan;  // the engine's mark of an annulus without variance
    }
    return RenderLinePlot(
        {Format("anisotropy, %lld disks", disks), "frequency / sqrt(N)", "anisotropy (dB)"}, x, y,
        nan, canvas, error);
  }
  const std::vector<float> image(analysis.spectrum_image().begin(),
                                 analysis.spectrum_image().end());
  return RenderSpectrumImage({Format("periodogram log10 P(f), |a|, |b| <= %d, %lld disks",
                                     analysis.max_frequency(), disks),
                              "frequency a (1 / side)", "frequency b"},
                             analysis.spectrum_image_side(), image, canvas, error);
}

// The fibre descriptors' plots (lengths in units of the fibre radius R).
bool DrawFibreDescriptors(const v1::FibreDescriptors& d, const std::string& what,
                          const Canvas& canvas, std::string* error) {
  const double r = d.fibre_radius();
  const std::string fibres =
      Format("%lld fibres, Vf %.4f", static_cast<long long>(d.fibre_count()), d.volume_fraction());
  const auto histogram_line = [r](const v1::Histogram& h, double scale, PlotSeries* s) {
    const int n = h.counts_size();
    int64_t total = 0;
    for (const int64_t c : h.counts()) total += c;
    const double width = (h.hi() - h.lo()) / n / scale;
    for (int k = 0; k < n; ++k) {
      s->x.push_back(h.lo() / scale + (k + 0.5) * width);
      s->y.push_back(total > 0 ? static_cast<double>(h.counts(k)) / (total * width) : 0);
    }
    (void)r;
  };
  if (what == "neighbours") {
    std::vector<PlotSeries> series;
    for (const v1::NeighbourDistances& n : d.nearest()) {
      PlotSeries s;
      s.label = Format("%d%s neighbour", n.k(), n.k() == 1 ? "st" : n.k() == 2 ? "nd" : "rd");
      histogram_line(n.histogram(), r, &s);
      series.push_back(std::move(s));
    }
    return RenderLinePlots(
        {"nearest-neighbour distances, " + fibres, "distance / R", "probability density"}, series,
        std::nan(""), canvas, error);
  }
  if (what == "ripley") {
    PlotSeries s;
    for (int k = 0; k < d.ripley_distance_size(); ++k) {
      s.x.push_back(d.ripley_distance(k) / r);
      s.y.push_back(d.ripley_l_minus_r(k) / r);
    }
    return RenderLinePlots({"Ripley's L(r) - r, " + fibres, "r / R", "(L(r) - r) / R"}, {s}, 0.0,
                           canvas, error);
  }
  if (what == "orientation") {
    const v1::Histogram& h = d.orientation();
    return RenderHistogram({Format("nearest-neighbour direction, %s (order %.3f)", fibres.c_str(),
                                   d.orientation_order()),
                            "direction (degrees)", "fibres"},
                           h.lo(), h.hi(), {h.counts().begin(), h.counts().end()}, canvas, error);
  }
  if (what == "voronoi") {
    const v1::Histogram& h = d.voronoi_area();
    return RenderHistogram(
        {Format("Voronoi cell areas, %s (CV %.4f)", fibres.c_str(), d.voronoi_area_cv()),
         "cell area / mean", "cells"},
        h.lo(), h.hi(), {h.counts().begin(), h.counts().end()}, canvas, error);
  }
  PlotSeries s;
  for (const v1::LocalVolumeFraction& w : d.local_volume_fraction()) {
    s.x.push_back(w.window_side() / (2 * r));
    s.y.push_back(w.sd());
  }
  return RenderLinePlots(
      {"local Vf spread, " + fibres, "window side / fibre diameter", "sd of the window Vf"}, {s},
      std::nan(""), canvas, error);
}

// `rdf`, `power`, `anisotropy` and `spectrum`: from Analyze.
Drawn DrawAnalysis(Client& client, const std::string& name, const std::string& what,
                   AnalyzeOptions options, const Canvas& canvas) {
  Drawn drawn;
  options.include_spectrum_image = what == "spectrum";
  const bool fibre = what == "neighbours" || what == "ripley" || what == "orientation" ||
                     what == "voronoi" || what == "local-vf";
  options.include_fibre_descriptors = fibre;
  if (fibre && options.max_frequency == 0) options.max_frequency = 1;  // the spectrum is unused
  v1::Analysis analysis;
  drawn.status = CallAnalyze(client, name, options, &analysis);
  if (!drawn.status.ok()) return drawn;
  if (fibre) {
    if (!analysis.fibre_descriptors_unavailable_reason().empty()) {
      drawn.status = grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                                  "no fibre descriptors for this session: " +
                                      analysis.fibre_descriptors_unavailable_reason());
      return drawn;
    }
    drawn.ok = DrawFibreDescriptors(analysis.fibre_descriptors(), what, canvas, &drawn.error);
    return drawn;
  }
  if (what == "rdf") {
    if (!analysis.rdf_unavailable_reason().empty()) {
      drawn.status = grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                                  "no g(r) for this session: " + analysis.rdf_unavailable_reason());
      return drawn;
    }
    const std::vector<double> x(analysis.rdf_distance().begin(), analysis.rdf_distance().end());
    const std::vector<double> y(analysis.rdf_value().begin(), analysis.rdf_value().end());
    drawn.ok = RenderLinePlot({Format("radial distribution g(r), %lld disks",
                                      static_cast<long long>(analysis.disk_count())),
                               "r / d_hex", "g(r)"},
                              x, y, 1.0, canvas, &drawn.error);
    return drawn;
  }
  if (!analysis.spectrum_unavailable_reason().empty()) {
    drawn.status = grpc::Status(
        grpc::StatusCode::FAILED_PRECONDITION,
        "no " + what + " picture for this session: " + analysis.spectrum_unavailable_reason());
    return drawn;
  }
  drawn.ok = DrawSpectrum(analysis, what, canvas, &drawn.error);
  return drawn;
}

class RenderCommand final : public Command {
 public:
  explicit RenderCommand(CLI::App* app)
      : Command(app->add_subcommand("render", "draw a session's packing, mesh or figures")) {
    CLI::App* c = subcommand();
    AddNameArgument(c, &name_);
    c->add_option("--what", what_,
                  "packing | mesh | angles | power | anisotropy | spectrum | rdf | neighbours | "
                  "ripley | orientation | voronoi | local-vf")
        ->required()
        ->check(
            CLI::IsMember({"packing", "mesh", "angles", "power", "anisotropy", "spectrum", "rdf",
                           "neighbours", "ripley", "orientation", "voronoi", "local-vf"}));
    c->add_option("--out", out_, "picture file: .svg or .png")->required();
    c->add_option("--width", width_, "width in pixels (default 800)")->check(CLI::Range(16, 8192));
    c->add_option("--height", height_,
                  "height in pixels (default: the width for packing, mesh and spectrum, 5/8 "
                  "of it for the plots)")
        ->check(CLI::Range(16, 8192));
    c->add_option("--view", view_,
                  "surface sessions: the direction the eye looks along, X,Y,Z (default 0,0,-1: "
                  "from +z, y up)")
        ->delimiter(',')
        ->expected(3)
        ->check(CLI::Number);
    AddAnalyzeOptions(c, &analyze_options_);
    c->footer(
        "What is drawn (--what):\n"
        "  packing     the disks at half their radius (the non-overlapping disks of the density,\n"
        "              as the paper's figures show them) in the domain outline; on the torus the\n"
        "              disks across an edge show on both sides\n"
        "  mesh        the Delaunay triangles, obtuse ones filled red (the paper's Figures 8 and\n"
        "              9); torus triangles drawn with their periodic offsets, clipped to the "
        "square;\n"
        "              a surface session's restricted Delaunay mesh as a shaded orthographic\n"
        "              view along --view (flat shading, far triangles first, obtuse ones red)\n"
        "  angles      the histogram of triangle angles (degrees)\n"
        "  power       the radial power against frequency / sqrt(N) (torus only)\n"
        "  anisotropy  the anisotropy in dB against frequency / sqrt(N) (torus only)\n"
        "  spectrum    the periodogram P(f) on [-m, m]^2, log-scaled grey (torus only;\n"
        "              --max-frequency sets m)\n"
        "  rdf         g(r) against r / d_hex, with g = 1 dashed (--rdf-bins, --rdf-max)\n"
        "The fibre descriptors (torus; fibres of radius R, r / 2 outside fibre sessions):\n"
        "  neighbours  1st to 3rd nearest-neighbour distance distributions against d / R\n"
        "  ripley      Ripley's L(r) - r against r / R (0 dashed: no correlation)\n"
        "  orientation the nearest neighbour's direction (degrees)\n"
        "  voronoi     the Voronoi cell areas over their mean\n"
        "  local-vf    the sd of the local Vf against the window side (fibre diameters)\n"
        "The format follows --out's extension (.svg or .png). Polygon sessions have no power,\n"
        "anisotropy or spectrum: those exit 1 with the reason. The deadline is 300 s unless\n"
        "--timeout is given.\n"
        "Examples:\n"
        "  disktune render my-session --what mesh --out mesh.svg\n"
        "  disktune render my-surface --what mesh --out homer.png --view 1,-0.5,-1\n"
        "  disktune render my-session --what spectrum --out spectrum.png --max-frequency 200\n");
  }

  double default_timeout_seconds() const override { return kDefaultAnalyzeTimeoutSeconds; }

  int Run(Client& client, const GlobalOptions&) override {
    const std::string name = SessionName(name_);
    Canvas canvas;
    if (!ImageFormatForPath(out_, &canvas.format)) {
      throw UsageError{"--out must name a .svg or .png file, got \"" + out_ + "\""};
    }
    if (view_.size() != 3) {
      throw UsageError{"--view takes three numbers, X,Y,Z"};
    }
    const bool square = what_ == "packing" || what_ == "mesh" || what_ == "spectrum";
    canvas.path = out_;
    canvas.width = width_ > 0 ? width_ : 800;
    canvas.height = height_ > 0 ? height_ : (square ? canvas.width : canvas.width * 5 / 8);
    if (canvas.height < 16) canvas.height = 16;
    const Drawn drawn =
        what_ == "packing" || what_ == "mesh"
            ? DrawGeometry(client, name, what_, {view_[0], view_[1], view_[2]}, canvas)
        : what_ == "angles" ? DrawAngles(client, name, canvas)
                            : DrawAnalysis(client, name, what_, analyze_options_, canvas);
    if (!drawn.status.ok()) return client.Fail(drawn.status);
    if (!drawn.ok) throw UsageError{drawn.error};
    std::cerr << "wrote the " << what_ << " picture (" << canvas.width << " x " << canvas.height
              << ") to " << out_ << "\n";
    return 0;
  }

 private:
  std::string name_;
  std::string what_;
  std::string out_;
  int width_ = 0;
  int height_ = 0;
  std::vector<double> view_ = {0, 0, -1};
  AnalyzeOptions analyze_options_;
};

}  // namespace

std::unique_ptr<Command> AddRenderCommand(CLI::App* app) {
  return std::make_unique<RenderCommand>(app);
}

}  // namespace disktune::cli

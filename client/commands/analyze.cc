// `disktune analyze NAME`: the periodogram's figures (torus only), |psi6| and g(r), optionally
// written as CSV (--csv, --rdf-csv).
#include <cmath>
#include <iostream>
#include <memory>
#include <span>
#include <string>

#include "client/analyze_call.h"
#include "client/commands/commands.h"
#include "client/csv_writer.h"
#include "client/output.h"

namespace disktune::cli {
namespace {

namespace v1 = disktune::v1;

template <typename Repeated>
std::span<const double> Values(const Repeated& field) {
  return std::span<const double>(field.data(), field.size());
}

void PrintRdfLine(const v1::Analysis& analysis) {
  if (!analysis.rdf_unavailable_reason().empty()) {
    PrintField("g(r)", analysis.rdf_unavailable_reason());
    return;
  }
  if (analysis.rdf_value_size() == 0) return;
  int peak = 0, first = -1;
  for (int k = 0; k < analysis.rdf_value_size(); ++k) {
    if (analysis.rdf_value(k) > analysis.rdf_value(peak)) peak = k;
    if (first < 0 && analysis.rdf_value(k) > 0) first = k;
  }
  const double width = analysis.rdf_value_size() > 1
                           ? analysis.rdf_distance(1) - analysis.rdf_distance(0)
                           : 2 * analysis.rdf_distance(0);
  PrintField(
      "g(r)",
      Format("zero below %.3f d_hex, peak %.3f at %.3f d_hex (%d bins to %.3g "
             "d_hex = %.6g; %lld reference disks)",
             first < 0 ? 0 : analysis.rdf_distance(first) - width / 2, analysis.rdf_value(peak),
             analysis.rdf_distance(peak), analysis.rdf_value_size(),
             analysis.rdf_distance(analysis.rdf_value_size() - 1) + width / 2,
             analysis.rdf_hex_spacing(), static_cast<long long>(analysis.rdf_reference_count())));
}

void PrintSpectrumLines(const v1::Analysis& analysis) {
  if (!analysis.spectrum_unavailable_reason().empty()) {
    PrintField("spectrum", analysis.spectrum_unavailable_reason());
    return;
  }
  PrintField("spectrum", Format("%d annuli (max frequency %d / side)", analysis.frequency_size(),
                                analysis.max_frequency()));
  PrintField("peak", Format("power %.4f at frequency %.4f sqrt(N)", analysis.peak_power(),
                            analysis.peak_frequency()));
  PrintField("low-frequency power",
             Format("%.5f (mean over (0, 0.5] sqrt(N))", analysis.low_frequency_power()));
  double mean_anisotropy = 0;
  int counted = 0;
  for (int k = 0; k < analysis.frequency_size(); ++k) {
    if (analysis.frequency(k) >= 0.5 && std::isfinite(analysis.anisotropy_db(k))) {
      mean_anisotropy += analysis.anisotropy_db(k);
      ++counted;
    }
  }
  if (counted > 0) {
    PrintField("anisotropy",
               Format("mean %.3f dB over frequencies >= 0.5 sqrt(N)", mean_anisotropy / counted));
  }
}

// The fibre descriptors, lengths in units of the fibre radius R.
void PrintFibreLines(const v1::Analysis& analysis) {
  if (!analysis.fibre_descriptors_unavailable_reason().empty()) {
    PrintField("fibres", analysis.fibre_descriptors_unavailable_reason());
    return;
  }
  if (!analysis.has_fibre_descriptors()) return;
  const v1::FibreDescriptors& d = analysis.fibre_descriptors();
  const double r = d.fibre_radius();
  PrintField("fibres", Format("%lld of radius R = %.9g, Vf %.6f",
                              static_cast<long long>(d.fibre_count()), r, d.volume_fraction()));
  std::string nn;
  for (const v1::NeighbourDistances& n : d.nearest()) {
    nn += Format("%s%d: %.3f R (sd %.3f, %.3f to %.3f)", nn.empty() ? "" : "; ", n.k(),
                 n.mean() / r, n.sd() / r, n.min() / r, n.max() / r);
  }
  PrintField("neighbour distances", nn);
  int low = 0;
  for (int k = 0; k < d.ripley_l_minus_r_size(); ++k) {
    if (d.ripley_l_minus_r(k) < d.ripley_l_minus_r(low)) low = k;
  }
  if (d.ripley_l_minus_r_size() > 0) {
    PrintField("Ripley L(r) - r",
               Format("min %.3f R at r = %.2f R; %.3f R at r = %.2f R", d.ripley_l_minus_r(low) / r,
                      d.ripley_distance(low) / r, d.ripley_l_minus_r().rbegin()[0] / r,
                      d.ripley_distance().rbegin()[0] / r));
  }
  PrintField("neighbour direction",
             Format("order %.4f (0 isotropic), chi-square %.1f over %d bins", d.orientation_order(),
                    d.orientation_chi_square(), d.orientation().counts_size()));
  PrintField("Voronoi area CV", Format("%.4f", d.voronoi_area_cv()));
  std::string local;
  for (const v1::LocalVolumeFraction& w : d.local_volume_fraction()) {
    local += Format("%s%g d: sd %.4f (%.3f to %.3f)", local.empty() ? "" : "; ",
                    w.window_diameters(), w.sd(), w.min(), w.max());
  }
  PrintField("local Vf", local);
}

class AnalyzeCommand final : public Command {
 public:
  explicit AnalyzeCommand(CLI::App* app)
      : Command(app->add_subcommand("analyze", "show a session's periodogram figures and |psi6|")) {
    CLI::App* c = subcommand();
    AddNameArgument(c, &name_);
    c->add_option("--csv", csv_path_,
                  "write the radial power as CSV frequency,power,anisotropy_db");
    c->add_option("--rdf-csv", rdf_csv_path_, "write g(r) as CSV distance,g (distance / d_hex)");
    c->add_flag("--fibre-descriptors", options_.include_fibre_descriptors,
                "also the fibre descriptors (torus): neighbour distances, Ripley's L - r, "
                "neighbour direction, Voronoi area CV, local Vf");
    AddAnalyzeOptions(c, &options_);
    c->footer(
        "Frequencies are normalised by sqrt(N) (PSA's convention): MPS peaks near 1.1 with a\n"
        "low-frequency power under 0.1. g(r), the radial distribution function (1 for\n"
        "uncorrelated points, 0 below the conflict distance r / d_hex), is computed on the torus\n"
        "over all disks and in polygons over the disks at least --rdf-max d_hex inside (the\n"
        "border estimator). Polygon sessions report |psi6| and g(r) only (the periodogram needs\n"
        "the torus); surface sessions g(r) with 3D distances (the border estimator on an open\n"
        "surface) and the mean local |psi6| in the tangent planes. --json prints the Analysis\n"
        "message. The deadline is 300 s unless --timeout is given (10^5 disks take several\n"
        "seconds at the default frequency).\n");
  }

  double default_timeout_seconds() const override { return kDefaultAnalyzeTimeoutSeconds; }

  int Run(Client& client, const GlobalOptions& global) override {
    v1::Analysis analysis;
    const grpc::Status status = CallAnalyze(client, SessionName(name_), options_, &analysis);
    if (!status.ok()) return client.Fail(status);
    if (!rdf_csv_path_.empty()) {
      if (!analysis.rdf_unavailable_reason().empty()) {
        std::cerr << "no g(r) to write: " << analysis.rdf_unavailable_reason() << "\n";
        return kExitRpcFailure;
      }
      CsvWriter csv("distance,g");
      csv.AppendColumns({Values(analysis.rdf_distance()), Values(analysis.rdf_value())});
      WriteFile(rdf_csv_path_, [&](std::ostream& out) { out << csv.text(); });
      std::cerr << "wrote " << analysis.rdf_value_size() << " g(r) bins to " << rdf_csv_path_
                << "\n";
    }
    if (!csv_path_.empty()) {
      if (!analysis.spectrum_unavailable_reason().empty()) {
        std::cerr << "no spectrum to write: " << analysis.spectrum_unavailable_reason() << "\n";
        return kExitRpcFailure;
      }
      CsvWriter csv("frequency,power,anisotropy_db");
      csv.AppendColumns({Values(analysis.frequency()), Values(analysis.power()),
                         Values(analysis.anisotropy_db())});
      WriteFile(csv_path_, [&](std::ostream& out) { out << csv.text(); });
      std::cerr << "wrote " << analysis.frequency_size() << " annuli to " << csv_path_ << "\n";
    }
    if (global.json) {
      std::cout << ToJson(analysis);
      return 0;
    }
    PrintField("revision", std::to_string(analysis.revision()));
    PrintField("disks", std::to_string(analysis.disk_count()));
    if (analysis.psi6_global_unavailable_reason().empty()) {
      PrintField("psi6", Format("global %.4f, mean local %.4f", analysis.psi6_global(),
                                analysis.psi6_mean_local()));
    } else {
      // A surface: the local figure only (the tangent planes share no frame).
      PrintField("psi6", Format("mean local %.4f (no global psi6 on a surface)",
                                analysis.psi6_mean_local()));
    }
    PrintRdfLine(analysis);
    PrintSpectrumLines(analysis);
    PrintFibreLines(analysis);
    return 0;
  }

 private:
  std::string name_;
  std::string csv_path_;
  std::string rdf_csv_path_;
  AnalyzeOptions options_;
};

}  // namespace

std::unique_ptr<Command> AddAnalyzeCommand(CLI::App* app) {
  return std::make_unique<AnalyzeCommand>(app);
}

}  // namespace disktune::cli

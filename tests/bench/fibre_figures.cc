// Issue 14's figures (paper section 6.2, Figure 14): fibre RVEs tuned from MPS to a fibre volume
// fraction beside the references at the same Vf, the hexagonal and square lattices and random
// sequential adsorption (RSA, which jams below 0.55), by the descriptors of
// server/engine/analysis/fibre_descriptors.h; and the acceptance figures of every seed (Vf within
// one fibre, conflict-free and maximal, global |psi6| and low-frequency power against the MPS it
// came from). Prints Markdown tables; with --plots DIR writes the comparison plots (PNG, cairo).
//
//   fibre_figures [--fibres N] [--vf VF] [--gap G (in units of R)] [--seeds S] [--plots DIR]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include "client/render.h"
#include "server/engine/analysis/fibre_descriptors.h"
#include "server/engine/analysis/radial_distribution.h"
#include "server/engine/analysis/spectral_analysis.h"
#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/packing/packing_verifier.h"
#include "server/engine/sampling/fibre_references.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"
#include "server/engine/tuning/density_tuner.h"
#include "server/engine/tuning/fibre_parameters.h"

namespace disktune {
namespace {

struct Args {
  int64_t fibres = 1000;
  double vf = 0.67;
  double gap = 0.05;  // in units of R
  int seeds = 10;
  std::string plots;
};

struct Row {
  std::string name;
  FibreDescriptors d;
  RadialDistribution rdf;
  double psi6 = 0;
  double low_power = 0;
};

double LowPower(const Packing& packing) {
  const int m = static_cast<int>(std::ceil(2.5 * std::sqrt(static_cast<double>(packing.size()))));
  return LowFrequencyPower(*RadialPeriodogram(packing, m));
}

Row Describe(const std::string& name, const Packing& packing, double r) {
  Row row;
  row.name = name;
  FibreDescriptorOptions options;
  options.fibre_radius = r;
  row.d = *ComputeFibreDescriptors(packing, options);
  row.rdf = *ComputeRadialDistribution(packing, {});
  row.psi6 = BondOrientationalOrder(packing)->global_psi6;
  row.low_power = LowPower(packing);
  return row;
}

void PrintTable(const std::vector<Row>& rows) {
  std::printf(
      "\n| arrangement | Vf | NN1 / R | NN2 / R | NN3 / R | (L - r) / R at 3 R, 6 R | NN direction "
      "order "
      "| NN direction chi^2 | Voronoi area CV | local Vf sd, 2 / 4 / 8 d | g(r) peak | |psi6| "
      "| low-freq. power |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Row& row : rows) {
    const FibreDescriptors& d = row.d;
    const double r = d.fibre_radius;
    // L - r at a distance, from the nearest step of the K curve.
    const auto l_at = [&](double t) {
      size_t best = 0;
      for (size_t k = 0; k < d.ripley_distance.size(); ++k) {
        if (std::abs(d.ripley_distance[k] - t) < std::abs(d.ripley_distance[best] - t)) best = k;
      }
      return d.ripley_l_minus_r[best] / r;
    };
    std::string local;
    for (const LocalVolumeFraction& w : d.local_volume_fraction) {
      if (w.window_diameters == 2 || w.window_diameters == 4 || w.window_diameters == 8) {
        local += (local.empty() ? "" : " / ") + std::to_string(w.sd).substr(0, 6);
      }
    }
    double peak = 0, at = 0;
    for (size_t k = 0; k < row.rdf.value.size(); ++k) {
      if (row.rdf.value[k] > peak) peak = row.rdf.value[k], at = row.rdf.distance[k];
    }
    std::printf(
        "| %s | %.4f | %.3f (sd %.3f) | %.3f (sd %.3f) | %.3f (sd %.3f) | %.3f, %.3f | %.3f | %.0f "
        "| "
        "%.4f | %s | %.1f at %.2f d_hex | %.3f | %.4f |\n",
        row.name.c_str(), d.volume_fraction, d.nearest[0].mean / r, d.nearest[0].sd / r,
        d.nearest[1].mean / r, d.nearest[1].sd / r, d.nearest[2].mean / r, d.nearest[2].sd / r,
        l_at(3 * r), l_at(6 * r), d.orientation_order, d.orientation_chi_square, d.voronoi_area_cv,
        local.c_str(), peak, at, row.psi6, row.low_power);
  }
}

PlotSeries HistogramSeries(const std::string& label, const Histogram& h, double scale) {
  PlotSeries s;
  s.label = label;
  int64_t total = 0;
  for (const int64_t c : h.counts) total += c;
  const double width = h.bin_width() / scale;
  for (size_t k = 0; k < h.counts.size(); ++k) {
    s.x.push_back(h.lo / scale + (k + 0.5) * width);
    s.y.push_back(static_cast<double>(h.counts[k]) / (static_cast<double>(total) * width));
  }
  return s;
}

void WritePlots(const std::vector<Row>& rows, const std::string& dir) {
  const auto draw = [&](const std::string& file, const PlotText& text,
                        const std::vector<PlotSeries>& series, double reference) {
    Canvas canvas;
    canvas.path = dir + "/" + file;
    canvas.width = 800;
    canvas.height = 500;
    std::string error;
    if (!RenderLinePlots(text, series, reference, canvas, &error)) {
      std::fprintf(stderr, "%s: %s\n", canvas.path.c_str(), error.c_str());
    } else {
      std::fprintf(stderr, "wrote %s\n", canvas.path.c_str());
    }
  };
  std::vector<PlotSeries> nn, ripley, orientation, voronoi, local, rdf;
  for (const Row& row : rows) {
    const double r = row.d.fibre_radius;
    nn.push_back(HistogramSeries(row.name, row.d.nearest[0].histogram, r));
    orientation.push_back(HistogramSeries(row.name, row.d.orientation, 1.0));
    voronoi.push_back(HistogramSeries(row.name, row.d.voronoi_area, 1.0));
    PlotSeries k{row.name, {}, {}}, w{row.name, {}, {}},
        g{row.name, row.rdf.distance, row.rdf.value};
    for (size_t i = 0; i < row.d.ripley_distance.size(); ++i) {
      k.x.push_back(row.d.ripley_distance[i] / r);
      k.y.push_back(row.d.ripley_l_minus_r[i] / r);
    }
    for (const LocalVolumeFraction& v : row.d.local_volume_fraction) {
      w.x.push_back(v.window_side / (2 * r));
      w.y.push_back(v.sd);
    }
    ripley.push_back(std::move(k));
    local.push_back(std::move(w));
    rdf.push_back(std::move(g));
  }
  const double none = std::nan("");
  draw("fibre_nn1.png", {"1st nearest-neighbour distance", "distance / R", "probability density"},
       nn, none);
  draw("fibre_ripley.png", {"Ripley's L(r) - r", "r / R", "(L(r) - r) / R"}, ripley, 0.0);
  draw("fibre_orientation.png", {"nearest-neighbour direction", "degrees", "probability density"},
       orientation, none);
  draw("fibre_voronoi.png", {"Voronoi cell areas", "area / mean", "probability density"}, voronoi,
       none);
  draw("fibre_local_vf.png", {"local Vf spread", "window side / fibre diameter", "sd of the Vf"},
       local, none);
  draw("fibre_rdf.png", {"radial distribution g(r)", "r / d_hex", "g(r)"}, rdf, 1.0);
}

int Run(const Args& args) {
  const Domain torus = *Domain::PeriodicSquare(1.0);
  const double r = std::sqrt(args.vf / (static_cast<double>(args.fibres) * std::numbers::pi));
  const FibreParameters fibres{r, args.gap * r};
  const double one_fibre = std::numbers::pi * r * r;
  std::printf(
      "Fibre RVEs: unit torus, R = %.6g (about %lld fibres at Vf %.2f), gap %.3g R, "
      "MPS then the automatic tuner to the Vf.\n\n",
      r, static_cast<long long>(args.fibres), args.vf, args.gap);
  std::printf(
      "| seed | MPS Vf | tuned Vf | off by (fibres) | valid | |psi6| | low-freq. power "
      "(MPS) | tune s |\n|---|---|---|---|---|---|---|---|\n");
  std::vector<Row> rows;
  bool all = true;
  for (int seed = 1; seed <= args.seeds; ++seed) {
    Packing packing = *SampleMaximalPoissonDisks(
        torus, *SizingFunction::Uniform(fibres.sampling_radius())->BindTo(torus), seed);
    const double mps_vf = FibreVolumeFraction(fibres, packing.size(), 1.0);
    const double mps_low = LowPower(packing);
    TuningOptions options;
    options.target_density = DensityForVolumeFraction(fibres, args.vf);
    options.seed = seed;
    auto tuner = DensityTuner::Create(packing, options);
    const TuningResult result = tuner->RunToStop(packing, RunControl());
    const PackingStats stats = *VerifyPacking(packing);
    const double vf = FibreVolumeFraction(fibres, packing.size(), 1.0);
    const double psi6 = BondOrientationalOrder(packing)->global_psi6;
    const double low = LowPower(packing);
    const bool ok = stats.conflict_free && stats.maximal &&
                    std::abs(vf - args.vf) <= one_fibre * (1 + 1e-9) && psi6 < 0.1 &&
                    low <= mps_low;
    all = all && ok;
    std::printf("| %d | %.4f | %.6f | %+.2f | %s | %.4f | %.4f (%.4f) | %.2f |\n", seed, mps_vf, vf,
                (vf - args.vf) / one_fibre, stats.conflict_free && stats.maximal ? "yes" : "NO",
                psi6, low, mps_low, result.progress.elapsed_seconds);
    if (seed == 1) rows.push_back(Describe("tuned MPS (seed 1)", packing, r));
  }
  const int64_t n = rows.front().d.fibre_count;
  const FibreReference hex = *HexagonalFibreLattice(1.0, args.vf, n);
  const FibreReference square = *SquareFibreLattice(1.0, args.vf, n);
  const FibreReference rsa =
      *RandomSequentialAdsorption(1.0, r, fibres.min_gap, args.vf, 2000 * n, 1);
  rows.push_back(Describe("hexagonal lattice", hex.packing, hex.fibre_radius));
  rows.push_back(Describe("square lattice", square.packing, square.fibre_radius));
  rows.push_back(Describe("RSA (jammed)", rsa.packing, rsa.fibre_radius));
  PrintTable(rows);
  std::printf(
      "\nEvery seed within one fibre, valid, |psi6| < 0.1 and low-frequency power no "
      "higher than its MPS: %s\n",
      all ? "yes" : "NO");
  if (!args.plots.empty()) WritePlots(rows, args.plots);
  return all ? 0 : 1;
}

}  // namespace
}  // namespace disktune

int main(int argc, char** argv) {
  disktune::Args args;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--fibres")
      args.fibres = std::atoll(argv[i + 1]);
    else if (flag == "--vf")
      args.vf = std::atof(argv[i + 1]);
    else if (flag == "--gap")
      args.gap = std::atof(argv[i + 1]);
    else if (flag == "--seeds")
      args.seeds = std::atoi(argv[i + 1]);
    else if (flag == "--plots")
      args.plots = argv[i + 1];
    else {
      std::fprintf(stderr,
                   "usage: fibre_figures [--fibres N] [--vf VF] [--gap G] [--seeds S] "
                   "[--plots DIR]\n");
      return 2;
    }
  }
  return disktune::Run(args);
}

// Issue 11 item 4 (the Table 3 half): non-obtuse tuning of the cases, over seeds, with the
// paper's Table 3 columns. Not a Google Benchmark: it prints one table row per case and seed, and
// a summary line per case.
//   build/tests/bench/nonobtuse_figures [--seeds 10] [--first-seed 1] [--case SUBSTRING]
//       [--max-subsegment X] [--max-idle-passes N] [--dump DIR]
// Seeds first-seed .. first-seed + seeds - 1 (one seed's run again: --first-seed S --seeds 1).
// --max-subsegment: the polygons' boundary sampled with sub-segments of at most X radii
// (BoundarySamplingOptions; 0, the default, as the plain maximal sampling).
// --max-idle-passes: NonObtuseOptions::max_idle_passes instead of its default (more search).
// --dump: for each run that keeps obtuse triangles, DIR/"case_seed" lists the radius ("r"), the
// tuned disks ("v x y pinned radius") and the final mesh ("t i j k"), to study what is left.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "server/engine/analysis/point_set_distance.h"
#include "server/engine/analysis/spectral_analysis.h"
#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"
#include "server/engine/mesh/delaunay_mesh.h"
#include "server/engine/nonobtuse/non_obtuse_tuner.h"
#include "server/engine/packing/packing_verifier.h"
#include "server/engine/sampling/boundary_sampling.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"

namespace disktune {
namespace {

struct Case {
  const char* name;
  const char* shape;  // a tests/data WKT file, or nullptr for the unit torus
  bool radial;
};

// r = 0.01 uniform; radial: r_max / r_min = 4 (0.005 at the centre to 0.02), slope 0.05.
constexpr Case kCases[] = {
    {"torus uniform", nullptr, false},
    {"torus radial", nullptr, true},
    {"l_shape_holes uniform", "l_shape_holes.wkt", false},
    {"l_shape_holes radial", "l_shape_holes.wkt", true},
    {"comb uniform", "comb.wkt", false},
    {"comb radial", "comb.wkt", true},
    {"annulus_notch uniform", "annulus_notch.wkt", false},
    {"annulus_notch radial", "annulus_notch.wkt", true},
};

Domain DomainOf(const Case& c) {
  if (c.shape == nullptr) return *Domain::PeriodicSquare(1.0);
  std::ifstream in(std::string(DISKTUNE_TEST_DATA_DIR) + "/" + c.shape);
  std::stringstream text;
  text << in.rdbuf();
  auto domain = Domain::FromWkt(text.str());
  if (!domain.ok()) {
    std::fprintf(stderr, "%s: %s\n", c.shape, std::string(domain.status().message()).c_str());
    std::exit(1);
  }
  return *std::move(domain);
}

absl::StatusOr<Packing> Initial(const Case& c, const Domain& domain, uint64_t seed,
                                double max_subsegment) {
  auto unbound = c.radial ? SizingFunction::Radial({0.5, 0.5}, 0.005, 0.05, 0.005, 0.02)
                          : SizingFunction::Uniform(0.01);
  if (!unbound.ok()) return unbound.status();
  auto sizing = unbound->BindTo(domain);
  if (!sizing.ok()) return sizing.status();
  if (c.shape == nullptr) return SampleMaximalPoissonDisks(domain, *sizing, seed);
  return SampleBoundaryConformingPacking(domain, *sizing, seed, {}, {},
                                         {.max_subsegment_radii = max_subsegment});
}

double LowPower(const Packing& packing) {
  const int m = static_cast<int>(std::ceil(0.6 * std::sqrt(static_cast<double>(packing.size()))));
  const auto spectrum = RadialPeriodogram(packing, m);
  return spectrum.ok() ? LowFrequencyPower(*spectrum) : -1;
}

struct Totals {
  int runs = 0, non_obtuse = 0, valid = 0;
  double worst_change = 0, sum_change = 0, min_theta_min = 180, sum_seconds = 0;
  int64_t obtuse_left = 0, relocations = 0, ejections = 0, injections = 0, resamplings = 0;
  // Polygon corners at which every valid packing keeps an obtuse triangle (sharp_corners.h).
  size_t forced_corners = 0;
  // Boundary sub-segments beside which every valid packing keeps one (forced_subsegments.h),
  // summed over the runs (each run's pinned disks are its own).
  size_t forced_subsegments = 0;
};

int Main(int first_seed, int seeds, const char* filter, double max_subsegment, int max_idle_passes,
         const char* dump) {
  std::printf(
      "| case | seed | v initial | v tuned | %% change | theta_min init | theta_min tuned | "
      "theta_max init | theta_max tuned | L_min init | L_min tuned | d_H %% | d_RMS %% | obtuse "
      "before | obtuse after | reloc / eject / inject / resample | valid | low-f power MPS / tuned "
      "| sec |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::vector<std::pair<const Case*, Totals>> summary;
  for (const Case& c : kCases) {
    if (filter != nullptr && std::strstr(c.name, filter) == nullptr) continue;
    const Domain domain = DomainOf(c);
    Totals totals;
    for (int seed = first_seed; seed < first_seed + seeds; ++seed) {
      auto packing = Initial(c, domain, static_cast<uint64_t>(seed), max_subsegment);
      if (!packing.ok()) {
        std::fprintf(stderr, "%s seed %d: %s\n", c.name, seed,
                     std::string(packing.status().message()).c_str());
        return 1;
      }
      const std::vector<Point2> initial = packing->centers();
      const double low_before = c.shape == nullptr ? LowPower(*packing) : -1;
      const auto start = std::chrono::steady_clock::now();
      NonObtuseOptions options;
      options.seed = static_cast<uint64_t>(seed);
      if (max_idle_passes > 0) options.max_idle_passes = max_idle_passes;
      auto tuner = NonObtuseTuner::Create(*packing, options);
      if (!tuner.ok()) {
        std::fprintf(stderr, "%s seed %d: %s\n", c.name, seed,
                     std::string(tuner.status().message()).c_str());
        return 1;
      }
      auto result = tuner->RunToStop(*packing, RunControl());
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (!result.ok()) {
        std::fprintf(stderr, "%s seed %d: %s\n", c.name, seed,
                     std::string(result.status().message()).c_str());
        return 1;
      }
      const auto stats = VerifyPacking(*packing);
      const bool valid = stats.ok() && stats->conflict_free && stats->maximal;
      const auto distance = ComputePointSetDistance(domain, packing->centers(), initial);
      const MeshQuality& a = result->initial_quality;
      const MeshQuality& b = result->final_quality;
      const double change =
          100.0 * static_cast<double>(packing->size() - static_cast<int64_t>(initial.size())) /
          static_cast<double>(initial.size());
      const NonObtuseProgress& p = result->progress;
      const double low_after = c.shape == nullptr ? LowPower(*packing) : -1;
      std::printf(
          "| %s | %d | %zu | %lld | %.2f | %.2f | %.2f | %.2f | %.2f | %.3f | %.3f | %.4f | %.4f | "
          "%lld | %lld | %lld / %lld / %lld / %lld | %s | %s | %.2f |\n",
          c.name, seed, initial.size(), static_cast<long long>(packing->size()), change,
          a.min_angle_deg, b.min_angle_deg, a.max_angle_deg, b.max_angle_deg, a.l_min, b.l_min,
          distance.ok() ? distance->percent(distance->a_to_b.max) : -1,
          distance.ok() ? distance->percent(distance->a_to_b.rms) : -1,
          static_cast<long long>(a.obtuse_count), static_cast<long long>(b.obtuse_count),
          static_cast<long long>(p.relocations), static_cast<long long>(p.ejections),
          static_cast<long long>(p.injections), static_cast<long long>(p.resamplings),
          valid ? "yes" : "NO",
          c.shape == nullptr ? (std::to_string(low_before).substr(0, 6) + " / " +
                                std::to_string(low_after).substr(0, 6))
                                   .c_str()
                             : "-",
          seconds);
      if (b.obtuse_count > 0) std::printf("|   | reason: %s |\n", result->reason.c_str());
      if (dump != nullptr && b.obtuse_count > 0) {
        const std::string path = std::string(dump) + "/" + c.name + "_" + std::to_string(seed);
        FILE* f = std::fopen(path.c_str(), "w");
        auto mesh = DelaunayMesh(*packing);
        if (f == nullptr || !mesh.ok()) {
          std::fprintf(stderr, "cannot dump to %s\n", path.c_str());
          return 1;
        }
        std::fprintf(f, "r %.17g\n", packing->max_radius());
        for (int32_t i = 0; i < packing->size(); ++i) {
          std::fprintf(f, "v %.17g %.17g %d %.17g\n", packing->center(i).x, packing->center(i).y,
                       packing->pinned(i) ? 1 : 0, packing->radius(i));
        }
        for (const auto& t : mesh->triangles) std::fprintf(f, "t %d %d %d\n", t[0], t[1], t[2]);
        std::fclose(f);
      }
      std::fflush(stdout);
      ++totals.runs;
      totals.non_obtuse += b.obtuse_count == 0 ? 1 : 0;
      totals.valid += valid ? 1 : 0;
      totals.worst_change = std::min(totals.worst_change, change);
      totals.sum_change += change;
      totals.min_theta_min = std::min(totals.min_theta_min, b.min_angle_deg);
      totals.sum_seconds += seconds;
      totals.obtuse_left += b.obtuse_count;
      totals.relocations += p.relocations;
      totals.ejections += p.ejections;
      totals.injections += p.injections;
      totals.resamplings += p.resamplings;
      totals.forced_corners = result->sharp_corners.size();
      totals.forced_subsegments += result->forced_subsegments.size();
    }
    summary.emplace_back(&c, totals);
  }
  std::printf(
      "\n| case | runs | non-obtuse | valid | mean %% change | worst %% change | theta_min tuned "
      "(min) | reloc / eject / inject / resample | obtuse left | forced corners | forced "
      "sub-segments | mean sec |\n|---|---|---|---|---|---|---|---|"
      "---|---|---|---|\n");
  for (const auto& [c, t] : summary) {
    std::printf(
        "| %s | %d | %d | %d | %.2f | %.2f | %.2f | %lld / %lld / %lld / %lld | %lld | %zu | %zu "
        "| %.2f |\n",
        c->name, t.runs, t.non_obtuse, t.valid, t.sum_change / t.runs, t.worst_change,
        t.min_theta_min, static_cast<long long>(t.relocations), static_cast<long long>(t.ejections),
        static_cast<long long>(t.injections), static_cast<long long>(t.resamplings),
        static_cast<long long>(t.obtuse_left), t.forced_corners, t.forced_subsegments,
        t.sum_seconds / t.runs);
  }
  return 0;
}

}  // namespace
}  // namespace disktune

int main(int argc, char** argv) {
  int seeds = 10;
  const char* filter = nullptr;
  double max_subsegment = 0;
  int first_seed = 1, max_idle_passes = 0;
  const char* dump = nullptr;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--seeds") == 0 && i + 1 < argc) {
      seeds = std::atoi(argv[++i]);
    } else if (std::strcmp(argv[i], "--first-seed") == 0 && i + 1 < argc) {
      first_seed = std::atoi(argv[++i]);
    } else if (std::strcmp(argv[i], "--max-idle-passes") == 0 && i + 1 < argc) {
      max_idle_passes = std::atoi(argv[++i]);
    } else if (std::strcmp(argv[i], "--dump") == 0 && i + 1 < argc) {
      dump = argv[++i];
    } else if (std::strcmp(argv[i], "--case") == 0 && i + 1 < argc) {
      filter = argv[++i];
    } else if (std::strcmp(argv[i], "--max-subsegment") == 0 && i + 1 < argc) {
      max_subsegment = std::atof(argv[++i]);
    } else {
      std::fprintf(stderr,
                   "usage: %s [--seeds N] [--first-seed S] [--case SUBSTRING] [--max-subsegment X] "
                   "[--max-idle-passes N] [--dump DIR]\n",
                   argv[0]);
      return 2;
    }
  }
  if (seeds < 1) seeds = 1;
  return disktune::Main(first_seed, seeds, filter, max_subsegment, max_idle_passes, dump);
}

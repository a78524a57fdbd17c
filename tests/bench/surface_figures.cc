// Issue 13 item 6 (the uniform half of Table 3): for each CGAL model (libcgal-demo's
// data/meshes/, extracted at build time), an MPS of about --disks disks (uniform radius), its
// restricted Delaunay mesh, non-obtuse tuning (SurfaceNonObtuseTuner) and the paper's columns:
// vertices before and after, theta_min and theta_max before and after, obtuse triangles before
// and after, d_H and d_RMS between the tuned and the initial centres (3D nearest neighbours, as
// analysis/point_set_distance.h does in the plane: its symmetric Hausdorff and RMS) as % of the
// bounding-box diagonal, and the seconds of the MPS and of the tuning. Not a Google Benchmark.
// A model whose mesh is not a manifold at that count (thin parts) is sampled again with twice the
// disks, up to 4x. With --density TARGET, each row is followed by density tuning of the same MPS
// (SurfaceDensityTuner) to TARGET: the density and disks before and after, its stop and seconds.
// Each uniform row is followed by a variable-sizing row (VariableRow: per-vertex radii growing
// by half with z, about as many disks): its disks, density, verdict, MPS and verification
// seconds and its restricted Delaunay mesh; then its Table 3 row in the uniform rows' format
// (model NAME-var, r/diag the smallest radius's, d_H and d_RMS likewise), tuned by
// SurfaceNonObtuseTuner with the sizing.
// With --phases, instead of the non-obtuse rows: the saturation density of each of the four
// surface density phases alone (targets 0.9 and 0.31) from the same MPS, with stall windows of
// max(2000, W N) attempts (--window-per-disk W, default 1 as the service's).
//   build/tests/bench/surface_figures [--disks 10000] [--seeds 1] [--model SUBSTRING]
//                                     [--density TARGET] [--phases [--window-per-disk W]]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/mesh_reader.h"
#include "server/engine/domain/surface_mesh.h"
#include "server/engine/domain/surface_sizing.h"
#include "server/engine/geometry/point_grid3.h"
#include "server/engine/mesh/restricted_delaunay_mesh.h"
#include "server/engine/nonobtuse/surface_density_tuner.h"
#include "server/engine/nonobtuse/surface_non_obtuse_tuner.h"
#include "server/engine/packing/surface_packing_verifier.h"
#include "server/engine/sampling/surface_mps.h"
#include "server/engine/tuning/tuning_phase.h"

namespace disktune {
namespace {

constexpr const char* kModels[] = {"elephant.off", "bunny00.off", "elk.off", "homer.off",
                                   "eight.off",    "camel.off",   "cow.off"};

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

absl::StatusOr<SurfaceMesh> ReadModel(const std::string& name) {
  const std::string path = std::string(DISKTUNE_CGAL_MESHES_DIR) + "/" + name;
  absl::StatusOr<cli::MeshData> data = cli::ReadMeshFile(path);
  if (!data.ok()) return data.status();
  std::vector<Point3> vertices;
  std::vector<MeshTriangle> triangles;
  for (size_t i = 0; i + 2 < data->coordinates.size(); i += 3) {
    vertices.push_back({data->coordinates[i], data->coordinates[i + 1], data->coordinates[i + 2]});
  }
  for (size_t i = 0; i + 2 < data->indices.size(); i += 3) {
    triangles.push_back({data->indices[i], data->indices[i + 1], data->indices[i + 2]});
  }
  return SurfaceMesh::Create(std::move(vertices), std::move(triangles));
}

// From each point of `a` to the nearest of `b` (both maximal packings of radius r of one surface:
// the nearest is within r (1 + eps), searched within 2 r, then everywhere).
void Directed(const std::vector<Point3>& a, const std::vector<Point3>& b, double r, double* max,
              double* sum2) {
  PointGrid3 grid(r);
  for (size_t i = 0; i < b.size(); ++i) grid.Insert(static_cast<int32_t>(i), b[i]);
  for (const Point3& p : a) {
    double best = 4 * r * r;
    bool found = false;
    grid.ForEachNear(p, 2 * r, [&](int32_t j) {
      const double d2 = SquaredDistance(p, b[static_cast<size_t>(j)]);
      if (d2 <= best) best = d2, found = true;
    });
    if (!found) {
      best = 1e300;
      for (const Point3& q : b) best = std::min(best, SquaredDistance(p, q));
    }
    *max = std::max(*max, std::sqrt(best));
    *sum2 += best;
  }
}

// The variable-sizing row beside a uniform one: r(v) = r1 (1 + 0.5 (z - zmin) / (zmax - zmin))
// per vertex (1-Lipschitz: its gradient is at most 0.5 r1 / (zmax - zmin)), r1 scaled from the
// uniform r so that the MPS holds about `want` disks; its MPS, verification (restricted power
// diagram) and restricted Delaunay mesh; then non-obtuse tuning of it, printed as a Table 3 row.
void VariableRow(const SurfaceMesh& mesh, const std::string& name, double r, double want,
                 int seed) {
  const Box3& box = mesh.bounding_box();
  const double diagonal = box.Diagonal();
  const auto radii = [&](double r1) {
    std::vector<double> out;
    out.reserve(mesh.vertices().size());
    for (const Point3& v : mesh.vertices()) {
      out.push_back(r1 * (1 + 0.5 * (v.z - box.lo.z) / (box.hi.z - box.lo.z)));
    }
    return out;
  };
  absl::StatusOr<SurfaceSizing> first = SurfaceSizing::Create(mesh, radii(r));
  if (!first.ok()) {
    std::printf("  variable: %s\n", std::string(first.status().message()).c_str());
    return;
  }
  const double r1 = r * std::sqrt(EstimateSurfaceMpsDiskCount(*first) / want);
  absl::StatusOr<SurfaceSizing> sizing = SurfaceSizing::Create(mesh, radii(r1));
  if (!sizing.ok()) {
    std::printf("  variable: %s\n", std::string(sizing.status().message()).c_str());
    return;
  }
  const auto mps_start = std::chrono::steady_clock::now();
  absl::StatusOr<SurfacePacking> packing =
      SampleSurfaceMaximalPoissonDisks(*sizing, static_cast<uint64_t>(seed));
  const double mps_seconds = Seconds(mps_start);
  if (!packing.ok()) {
    std::printf("  variable: %s\n", std::string(packing.status().message()).c_str());
    return;
  }
  const auto verify_start = std::chrono::steady_clock::now();
  absl::StatusOr<SurfacePackingStats> stats = VerifySurfacePacking(mesh, *packing);
  const double verify_seconds = Seconds(verify_start);
  if (!stats.ok()) {
    std::printf("  variable: %s\n", std::string(stats.status().message()).c_str());
    return;
  }
  absl::StatusOr<SurfaceTriangleMesh> rdt = RestrictedDelaunayMesh(mesh, *packing);
  std::string mesh_text;
  if (rdt.ok()) {
    const MeshQuality q = SurfaceMeshQuality(*rdt, packing->max_radius());
    char buffer[160];
    std::snprintf(buffer, sizeof buffer, "mesh %zu triangles, theta %.2f to %.2f, %lld obtuse",
                  rdt->triangles.size(), q.min_angle_deg, q.max_angle_deg,
                  static_cast<long long>(q.obtuse_count));
    mesh_text = buffer;
  } else {
    mesh_text = std::string(rdt.status().message().substr(0, 120));
  }
  std::printf(
      "  variable r/diag %.5f to %.5f: %zu disks, density %.4f, %s, %s (min ratio %.9f, max gap "
      "%.9f), mps %.2f s, verified in %.2f s; %s\n",
      packing->radius / diagonal, packing->max_radius() / diagonal, packing->centres.size(),
      stats->stats.density, stats->stats.conflict_free ? "conflict-free" : "NOT conflict-free",
      stats->stats.maximal ? "maximal" : "NOT maximal", stats->stats.min_distance_ratio,
      stats->stats.max_gap_ratio, mps_seconds, verify_seconds, mesh_text.c_str());
  std::fflush(stdout);
  if (!rdt.ok()) return;
  const auto tune_start = std::chrono::steady_clock::now();
  NonObtuseOptions options;
  options.seed = static_cast<uint64_t>(seed);
  absl::StatusOr<SurfaceNonObtuseTuner> tuner =
      SurfaceNonObtuseTuner::Create(*sizing, *packing, options);
  absl::StatusOr<SurfaceNonObtuseResult> result =
      tuner.ok() ? tuner->RunToStop(RunControl())
                 : absl::StatusOr<SurfaceNonObtuseResult>(tuner.status());
  const double tune_seconds = Seconds(tune_start);
  if (!result.ok()) {
    std::printf("  variable tuning: %s\n", std::string(result.status().message()).c_str());
    return;
  }
  const SurfacePacking tuned = tuner->packing();
  absl::StatusOr<SurfacePackingStats> tuned_stats = VerifySurfacePacking(mesh, tuned);
  const bool verified =
      tuned_stats.ok() && tuned_stats->stats.conflict_free && tuned_stats->stats.maximal;
  // Nearest neighbours: both maximal, the nearest within the largest radius.
  double d_h = 0, sum2 = 0;
  const double big = std::max(packing->max_radius(), tuned.max_radius());
  Directed(tuned.centres, packing->centres, big, &d_h, &sum2);
  Directed(packing->centres, tuned.centres, big, &d_h, &sum2);
  const double d_rms =
      std::sqrt(sum2 / static_cast<double>(tuned.centres.size() + packing->centres.size()));
  const MeshQuality& q0 = result->initial_quality;
  const MeshQuality& q1 = result->final_quality;
  const auto v0 = static_cast<double>(packing->centres.size());
  const auto v1 = static_cast<double>(tuned.centres.size());
  std::printf(
      "%-9s %4d %9.5f %6.0f %6.0f %+7.2f %6.2f %6.2f %6.2f %6.2f %5lld %5lld %6.3f %6.3f "
      "%6.2f %6.2f %s%s\n",
      (name + "-var").c_str(), seed, packing->radius / diagonal, v0, v1, 100 * (v1 / v0 - 1),
      q0.min_angle_deg, q1.min_angle_deg, q0.max_angle_deg, q1.max_angle_deg,
      static_cast<long long>(q0.obtuse_count), static_cast<long long>(q1.obtuse_count),
      100 * d_h / diagonal, 100 * d_rms / diagonal, mps_seconds, tune_seconds,
      std::string(NonObtuseStopName(result->stop)).c_str(), verified ? "" : " NOT VERIFIED");
  std::fflush(stdout);
}

int Main(int argc, char** argv) {
  double disks = 10000;
  int seeds = 1;
  const char* only = nullptr;
  double density_target = 0;
  bool phases = false;
  double window_per_disk = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--disks") == 0 && i + 1 < argc) {
      disks = std::atof(argv[++i]);
    } else if (std::strcmp(argv[i], "--seeds") == 0 && i + 1 < argc) {
      seeds = std::atoi(argv[++i]);
    } else if (std::strcmp(argv[i], "--model") == 0 && i + 1 < argc) {
      only = argv[++i];
    } else if (std::strcmp(argv[i], "--density") == 0 && i + 1 < argc) {
      density_target = std::atof(argv[++i]);
    } else if (std::strcmp(argv[i], "--phases") == 0) {
      phases = true;
    } else if (std::strcmp(argv[i], "--window-per-disk") == 0 && i + 1 < argc) {
      window_per_disk = std::atof(argv[++i]);
    } else {
      std::fprintf(stderr,
                   "usage: %s [--disks N] [--seeds K] [--model SUBSTRING] [--density TARGET] "
                   "[--phases] [--window-per-disk W]\n",
                   argv[0]);
      return 2;
    }
  }
  std::printf("%-9s %4s %9s %6s %6s %7s %6s %6s %6s %6s %5s %5s %6s %6s %6s %6s %s\n", "model",
              "seed", "r/diag", "v0", "v", "dv%", "tmin0", "tmin", "tmax0", "tmax", "obt0", "obt",
              "dH%", "dRMS%", "mps_s", "tune_s", "stop");
  for (const char* model : kModels) {
    if (only != nullptr && std::strstr(model, only) == nullptr) continue;
    absl::StatusOr<SurfaceMesh> mesh = ReadModel(model);
    if (!mesh.ok()) {
      std::printf("%s: %s\n", model, std::string(mesh.status().message()).c_str());
      continue;
    }
    const double diagonal = mesh->bounding_box().Diagonal();
    const std::string name(model, std::strchr(model, '.'));
    for (int seed = 1; seed <= seeds; ++seed) {
      double want = disks;
      for (int tries = 0; tries < 3; ++tries, want *= 2) {
        const double r0 = 0.01 * diagonal;
        const double r = r0 * std::sqrt(EstimateSurfaceMpsDiskCount(*mesh, r0) / want);
        const auto mps_start = std::chrono::steady_clock::now();
        absl::StatusOr<SurfacePacking> initial =
            SampleSurfaceMaximalPoissonDisks(*mesh, r, static_cast<uint64_t>(seed));
        const double mps_seconds = Seconds(mps_start);
        if (!initial.ok()) {
          std::printf("%s: %s\n", model, std::string(initial.status().message()).c_str());
          break;
        }
        if (phases) {
          const double d0 = static_cast<double>(initial->centres.size()) * (std::numbers::pi / 4) *
                            r * r / mesh->area();
          struct Run {
            double target;
            std::optional<TuningPhase> phase;
          };
          for (const Run& run : {Run{0.9, TuningPhase::kInjectVoidDiameter},
                                 Run{0.9, TuningPhase::kInjectNeighborRepeller},
                                 Run{0.31, TuningPhase::kEjectVoidDiameter},
                                 Run{0.31, TuningPhase::kEjectNeighborAttractor}}) {
            TuningOptions density_options;
            density_options.target_density = run.target;
            density_options.phase = run.phase;
            density_options.seed = static_cast<uint64_t>(seed);
            density_options.stall_window_per_disk = window_per_disk;
            const auto phase_start = std::chrono::steady_clock::now();
            absl::StatusOr<SurfaceDensityTuner> tuner =
                SurfaceDensityTuner::Create(*mesh, *initial, density_options);
            absl::StatusOr<TuningResult> reached =
                tuner.ok() ? tuner->RunToStop(RunControl())
                           : absl::StatusOr<TuningResult>(tuner.status());
            const std::string label = run.phase.has_value()
                                          ? std::string(PhaseName(*run.phase))
                                          : (run.target > d0 ? "up (in order)" : "down (in order)");
            if (!reached.ok()) {
              std::printf("%-9s %4d %s: %s\n", name.c_str(), seed, label.c_str(),
                          std::string(reached.status().message()).c_str());
              continue;
            }
            const SurfacePacking tuned = tuner->packing();
            absl::StatusOr<SurfacePackingStats> stats = VerifySurfacePacking(*mesh, tuned);
            const bool ok = stats.ok() && stats->stats.conflict_free && stats->stats.maximal;
            std::printf(
                "%-9s %4d %-24s density %.4f -> %.4f, %zu -> %zu disks, %lld attempts, %.1f s, "
                "%s%s\n",
                name.c_str(), seed, label.c_str(), d0, reached->progress.density,
                initial->centres.size(), tuned.centres.size(),
                static_cast<long long>(reached->progress.attempts), Seconds(phase_start),
                std::string(TuningStopName(reached->stop)).c_str(), ok ? "" : " NOT VERIFIED");
            std::fflush(stdout);
          }
          break;
        }
        const auto tune_start = std::chrono::steady_clock::now();
        NonObtuseOptions options;
        options.seed = static_cast<uint64_t>(seed);
        absl::StatusOr<SurfaceNonObtuseTuner> tuner =
            SurfaceNonObtuseTuner::Create(*mesh, *initial, options);
        if (!tuner.ok()) {
          std::printf("%-9s %4d %9.5f %6zu  (%s; twice the disks)\n", name.c_str(), seed,
                      r / diagonal, initial->centres.size(),
                      std::string(tuner.status().message().substr(0, 160)).c_str());
          continue;
        }
        absl::StatusOr<SurfaceNonObtuseResult> result = tuner->RunToStop(RunControl());
        const double tune_seconds = Seconds(tune_start);
        if (!result.ok()) {
          std::printf("%s: %s\n", model, std::string(result.status().message()).c_str());
          break;
        }
        const SurfacePacking tuned = tuner->packing();
        absl::StatusOr<SurfacePackingStats> stats = VerifySurfacePacking(*mesh, tuned);
        const bool verified = stats.ok() && stats->stats.conflict_free && stats->stats.maximal;
        double d_h = 0, sum2 = 0;
        Directed(tuned.centres, initial->centres, r, &d_h, &sum2);
        Directed(initial->centres, tuned.centres, r, &d_h, &sum2);
        const double d_rms =
            std::sqrt(sum2 / static_cast<double>(tuned.centres.size() + initial->centres.size()));
        const MeshQuality& q0 = result->initial_quality;
        const MeshQuality& q1 = result->final_quality;
        const auto v0 = static_cast<double>(initial->centres.size());
        const auto v1 = static_cast<double>(tuned.centres.size());
        std::printf(
            "%-9s %4d %9.5f %6.0f %6.0f %+7.2f %6.2f %6.2f %6.2f %6.2f %5lld %5lld %6.3f %6.3f "
            "%6.2f %6.2f %s%s\n",
            name.c_str(), seed, r / diagonal, v0, v1, 100 * (v1 / v0 - 1), q0.min_angle_deg,
            q1.min_angle_deg, q0.max_angle_deg, q1.max_angle_deg,
            static_cast<long long>(q0.obtuse_count), static_cast<long long>(q1.obtuse_count),
            100 * d_h / diagonal, 100 * d_rms / diagonal, mps_seconds, tune_seconds,
            std::string(NonObtuseStopName(result->stop)).c_str(), verified ? "" : " NOT VERIFIED");
        std::fflush(stdout);
        if (density_target > 0) {
          TuningOptions density_options;
          density_options.target_density = density_target;
          density_options.seed = static_cast<uint64_t>(seed);
          const auto density_start = std::chrono::steady_clock::now();
          absl::StatusOr<SurfaceDensityTuner> densifier =
              SurfaceDensityTuner::Create(*mesh, *initial, density_options);
          absl::StatusOr<TuningResult> reached =
              densifier.ok() ? densifier->RunToStop(RunControl())
                             : absl::StatusOr<TuningResult>(densifier.status());
          if (!reached.ok()) {
            std::printf("  density: %s\n", std::string(reached.status().message()).c_str());
          } else {
            const SurfacePacking dense = densifier->packing();
            absl::StatusOr<SurfacePackingStats> dense_stats = VerifySurfacePacking(*mesh, dense);
            const bool ok =
                dense_stats.ok() && dense_stats->stats.conflict_free && dense_stats->stats.maximal;
            std::printf(
                "  density %.4f -> %.4f (target %.3f): %.0f -> %zu disks, %lld attempts, "
                "%.2f s, %s%s\n",
                v0 * (std::numbers::pi / 4) * r * r / mesh->area(), reached->progress.density,
                density_target, v0, dense.centres.size(),
                static_cast<long long>(reached->progress.attempts), Seconds(density_start),
                std::string(TuningStopName(reached->stop)).c_str(), ok ? "" : " NOT VERIFIED");
          }
        }
        VariableRow(*mesh, name, r, want, seed);
        break;
      }
    }
  }
  return 0;
}

}  // namespace
}  // namespace disktune

int main(int argc, char** argv) { return disktune::Main(argc, argv); }

// Tuning of variable surface packings (issue 13 items 4 and 6, per-vertex radii): over several
// seeds on an icosphere and the elephant with a sizing growing with height, non-obtuse tuning
// leaves a packing the surface verifier finds conflict-free and maximal (by its variable rules),
// every radius the sizing's at its centre, with fewer obtuse triangles (none, or the stop reason
// says why); the same packing for a seed however Run is sliced; each density phase moves the
// density its way, verified at slice ends and at the end;
// a variable packing without its sizing, or with radii not the sizing's, is refused.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "client/mesh_reader.h"
#include "gtest/gtest.h"
#include "server/engine/domain/surface_sizing.h"
#include "server/engine/mesh/restricted_delaunay_mesh.h"
#include "server/engine/nonobtuse/surface_density_tuner.h"
#include "server/engine/nonobtuse/surface_non_obtuse_tuner.h"
#include "server/engine/packing/surface_packing_verifier.h"
#include "server/engine/sampling/surface_mps.h"
#include "server/engine/tuning/tuning_phase.h"
#include "tests/engine/surface_model_test_util.h"
#include "tests/engine/surface_test_util.h"

namespace disktune {
namespace {

// r(v) = r0 (1 + k (z - zmin) / (zmax - zmin)): from r0 at the bottom to (1 + k) r0 at the top.
SurfaceSizing HeightSizing(const SurfaceMesh& mesh, double r0, double k) {
  const Box3& box = mesh.bounding_box();
  std::vector<double> radii;
  for (const Point3& v : mesh.vertices()) {
    radii.push_back(r0 * (1 + k * (v.z - box.lo.z) / (box.hi.z - box.lo.z)));
  }
  absl::StatusOr<SurfaceSizing> sizing = SurfaceSizing::Create(mesh, std::move(radii));
  if (!sizing.ok()) {
    ADD_FAILURE() << sizing.status();
    std::abort();
  }
  return *std::move(sizing);
}

// r0 giving about `disks` disks with HeightSizing(mesh, r0, k).
double SmallestRadiusFor(const SurfaceMesh& mesh, double k, double disks) {
  const double r0 = 0.01 * mesh.bounding_box().Diagonal();
  return r0 * std::sqrt(EstimateSurfaceMpsDiskCount(HeightSizing(mesh, r0, k)) / disks);
}

// Verified conflict-free and maximal (variable rules), on the surface, radii the sizing's.
void ExpectGood(const SurfaceSizing& sizing, const SurfacePacking& packing) {
  const SurfaceMesh& mesh = sizing.mesh();
  ASSERT_TRUE(packing.variable());
  ASSERT_EQ(packing.radii.size(), packing.centres.size());
  absl::StatusOr<SurfacePackingStats> stats = VerifySurfacePacking(mesh, packing);
  ASSERT_TRUE(stats.ok()) << stats.status();
  EXPECT_TRUE(stats->stats.conflict_free) << stats->stats.min_distance_ratio;
  EXPECT_TRUE(stats->stats.maximal) << "max gap ratio " << stats->stats.max_gap_ratio;
  double smallest = packing.radii.empty() ? 0 : packing.radii[0];
  for (size_t i = 0; i < packing.centres.size(); ++i) {
    const Point3 p = packing.centres[i];
    ASSERT_LE(Distance(p, ClosestPointOnTriangle(p, mesh.triangle(packing.triangles[i]))),
              1e-9 * packing.radii[i])
        << "centre " << i;
    ASSERT_NEAR(packing.radii[i], sizing.RadiusAt(packing.triangles[i], p),
                1e-12 * packing.radii[i])
        << "centre " << i;
    smallest = std::min(smallest, packing.radii[i]);
  }
  EXPECT_EQ(packing.radius, smallest);
}

void TuneNonObtuse(const std::string& name, const SurfaceSizing& sizing, uint64_t seed) {
  SCOPED_TRACE(absl::StrCat(name, " seed ", seed));
  const SurfaceMesh& mesh = sizing.mesh();
  absl::StatusOr<SurfacePacking> initial = SampleSurfaceMaximalPoissonDisks(sizing, seed);
  ASSERT_TRUE(initial.ok()) << initial.status();
  const double unit = initial->max_radius();
  absl::StatusOr<SurfaceTriangleMesh> before = RestrictedDelaunayMesh(mesh, *initial);
  ASSERT_TRUE(before.ok()) << before.status();
  const MeshQuality q0 = SurfaceMeshQuality(*before, unit);
  ASSERT_GT(q0.obtuse_count, 0);

  NonObtuseOptions options;
  options.seed = seed;
  absl::StatusOr<SurfaceNonObtuseTuner> tuner =
      SurfaceNonObtuseTuner::Create(sizing, *initial, options);
  ASSERT_TRUE(tuner.ok()) << tuner.status();
  EXPECT_EQ(tuner->progress().obtuse_count, q0.obtuse_count);
  // In slices, the state verified at each slice end (every 20th, to keep the test short).
  std::optional<SurfaceNonObtuseResult> result;
  for (int slice = 0; !result.has_value(); ++slice) {
    absl::StatusOr<std::optional<SurfaceNonObtuseResult>> ran =
        tuner->Run(RunControl(), RunControl::Clock::now() + std::chrono::milliseconds(5));
    ASSERT_TRUE(ran.ok()) << ran.status();
    result = *std::move(ran);
    if (slice % 20 == 0 && !result.has_value()) ExpectGood(sizing, tuner->packing());
  }
  const SurfacePacking tuned = tuner->packing();
  ExpectGood(sizing, tuned);

  absl::StatusOr<SurfaceTriangleMesh> after = RestrictedDelaunayMesh(mesh, tuned);
  ASSERT_TRUE(after.ok()) << after.status();
  const MeshQuality q1 = SurfaceMeshQuality(*after, unit);
  EXPECT_EQ(result->initial_quality.obtuse_count, q0.obtuse_count);
  EXPECT_EQ(result->final_quality.obtuse_count, q1.obtuse_count);
  EXPECT_EQ(result->final_quality.vertex_count, static_cast<int64_t>(tuned.centres.size()));
  EXPECT_EQ(result->progress.disk_count, static_cast<int64_t>(tuned.centres.size()));
  EXPECT_EQ(result->progress.obtuse_count, q1.obtuse_count);
  EXPECT_LT(q1.obtuse_count, q0.obtuse_count);
  EXPECT_EQ(result->stop == NonObtuseStop::kNonObtuse, q1.obtuse_count == 0) << result->reason;
  if (q1.obtuse_count > 0) {
    EXPECT_EQ(result->stop, NonObtuseStop::kObtuseLeft);
    EXPECT_FALSE(result->reason.empty());
  }
  std::printf(
      "%s variable seed %llu: %zu -> %zu vertices (%+.1f %%), obtuse %lld -> %lld, max angle "
      "%.2f -> %.2f, min angle %.2f -> %.2f, %lld passes, %.2f s\n",
      name.c_str(), static_cast<unsigned long long>(seed), initial->centres.size(),
      tuned.centres.size(),
      100.0 * (static_cast<double>(tuned.centres.size()) /
                   static_cast<double>(initial->centres.size()) -
               1),
      static_cast<long long>(q0.obtuse_count), static_cast<long long>(q1.obtuse_count),
      q0.max_angle_deg, q1.max_angle_deg, q0.min_angle_deg, q1.min_angle_deg,
      static_cast<long long>(result->progress.passes), result->progress.elapsed_seconds);
}

TEST(SurfaceVariableNonObtuseTest, IcosphereEndsVerifiedWithFewerObtuse) {
  const SurfaceMesh mesh = MakeSurface(IcosphereMesh(1, 3));
  const SurfaceSizing sizing = HeightSizing(mesh, SmallestRadiusFor(mesh, 1, 800), 1);
  for (const uint64_t seed : {1, 2, 3}) TuneNonObtuse("icosphere", sizing, seed);
}

TEST(SurfaceVariableNonObtuseTest, ElephantEndsVerifiedWithFewerObtuse) {
  const SurfaceMesh mesh = ReadModel("elephant.off");
  const SurfaceSizing sizing = HeightSizing(mesh, SmallestRadiusFor(mesh, 0.5, 4000), 0.5);
  for (const uint64_t seed : {7, 8}) TuneNonObtuse("elephant", sizing, seed);
}

TEST(SurfaceVariableNonObtuseTest, RefusesAVariablePackingWithoutItsSizing) {
  const SurfaceMesh mesh = MakeSurface(IcosphereMesh(1, 2));
  const SurfaceSizing sizing = HeightSizing(mesh, 0.15, 1);
  absl::StatusOr<SurfacePacking> packing = SampleSurfaceMaximalPoissonDisks(sizing, 1);
  ASSERT_TRUE(packing.ok()) << packing.status();
  EXPECT_EQ(SurfaceNonObtuseTuner::Create(mesh, *packing, {}).status().code(),
            absl::StatusCode::kInvalidArgument);
  TuningOptions density;
  density.target_density = 0.6;
  EXPECT_EQ(SurfaceDensityTuner::Create(mesh, *packing, density).status().code(),
            absl::StatusCode::kInvalidArgument);
  // Radii that are not the sizing's at the centres.
  SurfacePacking wrong = *packing;
  wrong.radii[3] *= 1.1;
  EXPECT_EQ(SurfaceNonObtuseTuner::Create(sizing, wrong, {}).status().code(),
            absl::StatusCode::kInvalidArgument);
  // A uniform packing with a sizing.
  absl::StatusOr<SurfacePacking> uniform = SampleSurfaceMaximalPoissonDisks(mesh, 0.15, 1);
  ASSERT_TRUE(uniform.ok());
  EXPECT_EQ(SurfaceDensityTuner::Create(sizing, *uniform, density).status().code(),
            absl::StatusCode::kInvalidArgument);
}

// The same packing for the same seed, whether run to the stop or in slices of a millisecond;
// another seed gives another.
TEST(SurfaceVariableNonObtuseTest, DeterministicBySeedWhateverTheSlices) {
  const SurfaceMesh mesh = MakeSurface(IcosphereMesh(1, 3));
  const SurfaceSizing sizing = HeightSizing(mesh, SmallestRadiusFor(mesh, 1, 500), 1);
  absl::StatusOr<SurfacePacking> initial = SampleSurfaceMaximalPoissonDisks(sizing, 5);
  ASSERT_TRUE(initial.ok()) << initial.status();
  const auto tune = [&](uint64_t seed, bool sliced) {
    NonObtuseOptions options;
    options.seed = seed;
    absl::StatusOr<SurfaceNonObtuseTuner> tuner =
        SurfaceNonObtuseTuner::Create(sizing, *initial, options);
    EXPECT_TRUE(tuner.ok()) << tuner.status();
    if (!tuner.ok()) return SurfacePacking{};
    for (;;) {
      absl::StatusOr<std::optional<SurfaceNonObtuseResult>> ran =
          tuner->Run(RunControl(), sliced ? RunControl::Clock::now() + std::chrono::milliseconds(1)
                                          : RunControl::Clock::time_point::max());
      EXPECT_TRUE(ran.ok()) << ran.status();
      if (!ran.ok() || ran->has_value()) break;
    }
    return tuner->packing();
  };
  const SurfacePacking whole = tune(1, false);
  const SurfacePacking sliced = tune(1, true);
  ASSERT_EQ(whole.centres.size(), sliced.centres.size());
  for (size_t i = 0; i < whole.centres.size(); ++i) {
    ASSERT_TRUE(whole.centres[i] == sliced.centres[i]) << "centre " << i;
    ASSERT_EQ(whole.radii[i], sliced.radii[i]) << "centre " << i;
  }
  const SurfacePacking other = tune(2, false);
  EXPECT_FALSE(other.centres.size() == whole.centres.size() && other.centres == whole.centres);
}

// Tunes towards `target` with `phase` (unset: the direction's phases in order) in slices of a few
// milliseconds, verifying at every tenth slice end and at the end; the density reached.
double TuneDensity(const std::string& name, const SurfaceSizing& sizing, double target,
                   std::optional<TuningPhase> phase, uint64_t seed) {
  SCOPED_TRACE(absl::StrCat(name, " phase ",
                            phase.has_value() ? std::string(PhaseName(*phase)) : "auto", " target ",
                            target, " seed ", seed));
  absl::StatusOr<SurfacePacking> initial = SampleSurfaceMaximalPoissonDisks(sizing, seed);
  EXPECT_TRUE(initial.ok()) << initial.status();
  if (!initial.ok()) return 0;
  TuningOptions options;
  options.target_density = target;
  options.seed = seed;
  options.phase = phase;
  options.stall_window_min = 500;  // shorter windows: a quicker test, saturation a little short
  absl::StatusOr<SurfaceDensityTuner> tuner =
      SurfaceDensityTuner::Create(sizing, *initial, options);
  EXPECT_TRUE(tuner.ok()) << tuner.status();
  if (!tuner.ok()) return 0;
  const double start = tuner->progress().density;
  absl::StatusOr<SurfacePackingStats> initial_stats = VerifySurfacePacking(sizing.mesh(), *initial);
  EXPECT_TRUE(initial_stats.ok());
  if (initial_stats.ok()) {
    EXPECT_NEAR(initial_stats->stats.density, start, 1e-12);
  }
  std::optional<TuningResult> result;
  for (int slice = 0; !result.has_value(); ++slice) {
    absl::StatusOr<std::optional<TuningResult>> ran =
        tuner->Run(RunControl(), RunControl::Clock::now() + std::chrono::milliseconds(5));
    EXPECT_TRUE(ran.ok()) << ran.status();
    if (!ran.ok()) return 0;
    result = *std::move(ran);
    if (slice % 10 == 0 && !result.has_value()) ExpectGood(sizing, tuner->packing());
  }
  const SurfacePacking tuned = tuner->packing();
  ExpectGood(sizing, tuned);
  absl::StatusOr<SurfacePackingStats> stats = VerifySurfacePacking(sizing.mesh(), tuned);
  EXPECT_TRUE(stats.ok());
  if (stats.ok()) {
    EXPECT_NEAR(stats->stats.density, result->progress.density, 1e-9);
  }
  EXPECT_EQ(result->progress.disk_count, static_cast<int64_t>(tuned.centres.size()));
  EXPECT_TRUE(result->stop == TuningStop::kTargetReached || result->stop == TuningStop::kSaturated)
      << TuningStopName(result->stop);
  if (target > start) {
    EXPECT_GT(result->progress.density, start + 0.02);
  } else {
    EXPECT_LT(result->progress.density, start - 0.02);
  }
  std::printf(
      "%s variable %s seed %llu: density %.4f -> %.4f (target %.3f, %s), %zu -> %zu disks, %lld "
      "attempts, %.1f s\n",
      name.c_str(), phase.has_value() ? std::string(PhaseName(*phase)).c_str() : "auto",
      static_cast<unsigned long long>(seed), start, result->progress.density, target,
      std::string(TuningStopName(result->stop)).c_str(), initial->centres.size(),
      tuned.centres.size(), static_cast<long long>(result->progress.attempts),
      result->progress.elapsed_seconds);
  return result->progress.density;
}

// Each phase alone towards a target beyond its reach (it saturates), on a sphere whose disks
// grow by 3/4 from bottom to top; one test a seed (side by side under ctest -j2).
void EveryPhase(uint64_t seed) {
  const SurfaceMesh mesh = MakeSurface(IcosphereMesh(1, 3));
  const SurfaceSizing sizing = HeightSizing(mesh, 0.12, 0.75);
  TuneDensity("icosphere", sizing, 0.85, TuningPhase::kInjectVoidDiameter, seed);
  TuneDensity("icosphere", sizing, 0.85, TuningPhase::kInjectNeighborRepeller, seed);
  TuneDensity("icosphere", sizing, 0.32, TuningPhase::kEjectVoidDiameter, seed);
  TuneDensity("icosphere", sizing, 0.32, TuningPhase::kEjectNeighborAttractor, seed);
}

TEST(SurfaceVariableDensityTest, EveryPhaseMovesTheDensityItsWaySeed1) { EveryPhase(1); }
TEST(SurfaceVariableDensityTest, EveryPhaseMovesTheDensityItsWaySeed2) { EveryPhase(2); }

TEST(SurfaceVariableDensityTest, TargetsReachedOnATorus) {
  const SurfaceMesh mesh = MakeSurface(TorusMesh(1, 0.4, 48, 24));
  const SurfaceSizing sizing = HeightSizing(mesh, 0.04, 0.5);
  for (const uint64_t seed : {3, 4}) {
    TuneDensity("torus", sizing, 0.60, std::nullopt, seed);
    TuneDensity("torus", sizing, 0.49, std::nullopt, seed);
  }
}

}  // namespace
}  // namespace disktune

// Density tuning on surfaces (issue 13 item 4, the density phases): over several seeds on an
// icosphere and a torus, void-diameter injection raises the density and neighbour-attractor
// ejection lowers it to the target (or saturates), the packing verified conflict-free and maximal
// with its centres on the surface; bad options are refused.
#include "server/engine/nonobtuse/surface_density_tuner.h"

#include <cmath>
#include <numbers>
#include <string>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "server/engine/packing/surface_packing_verifier.h"
#include "server/engine/sampling/surface_mps.h"
#include "tests/engine/surface_test_util.h"

namespace disktune {
namespace {

void TuneTo(const std::string& name, const SurfaceMesh& mesh, double r, double target,
            uint64_t seed) {
  SCOPED_TRACE(absl::StrCat(name, " target ", target, " seed ", seed));
  absl::StatusOr<SurfacePacking> initial = SampleSurfaceMaximalPoissonDisks(mesh, r, seed);
  ASSERT_TRUE(initial.ok()) << initial.status();
  TuningOptions options;
  options.target_density = target;
  options.seed = seed;
  absl::StatusOr<SurfaceDensityTuner> tuner = SurfaceDensityTuner::Create(mesh, *initial, options);
  ASSERT_TRUE(tuner.ok()) << tuner.status();
  const double start = tuner->progress().density;
  absl::StatusOr<TuningResult> result = tuner->RunToStop(RunControl());
  ASSERT_TRUE(result.ok()) << result.status();
  const SurfacePacking tuned = tuner->packing();
  absl::StatusOr<SurfacePackingStats> stats = VerifySurfacePacking(mesh, tuned);
  ASSERT_TRUE(stats.ok()) << stats.status();
  EXPECT_TRUE(stats->stats.conflict_free);
  EXPECT_TRUE(stats->stats.maximal) << stats->stats.max_gap_ratio;
  EXPECT_NEAR(stats->stats.density, result->progress.density, 1e-12);
  EXPECT_EQ(result->progress.disk_count, static_cast<int64_t>(tuned.centres.size()));
  for (size_t i = 0; i < tuned.centres.size(); ++i) {
    const Point3 p = tuned.centres[i];
    ASSERT_LE(Distance(p, ClosestPointOnTriangle(p, mesh.triangle(tuned.triangles[i]))), 1e-9 * r);
  }
  const double unit = std::numbers::pi / 4 * r * r / mesh.area();
  if (result->stop == TuningStop::kTargetReached) {
    EXPECT_LE(std::fabs(result->progress.density - target), 2 * unit + 0.01);
  } else {
    EXPECT_EQ(result->stop, TuningStop::kSaturated);
  }
  // It moved towards the target either way.
  if (target > start) {
    EXPECT_GT(result->progress.density, start + 0.02);
  } else {
    EXPECT_LT(result->progress.density, start - 0.02);
  }
  std::printf("%s seed %llu: density %.4f -> %.4f (target %.3f, %s), %zu -> %zu disks\n",
              name.c_str(), static_cast<unsigned long long>(seed), start, result->progress.density,
              target, std::string(TuningStopName(result->stop)).c_str(), initial->centres.size(),
              tuned.centres.size());
}

TEST(SurfaceDensityTunerTest, InjectionRaisesAndEjectionLowersTheDensity) {
  const SurfaceMesh sphere = MakeSurface(IcosphereMesh(1, 3));
  const SurfaceMesh torus = MakeSurface(TorusMesh(1, 0.4, 48, 24));
  for (const uint64_t seed : {1, 2}) {
    TuneTo("icosphere", sphere, 0.08, 0.60, seed);
    TuneTo("icosphere", sphere, 0.08, 0.49, seed);
    TuneTo("torus", torus, 0.05, 0.60, seed + 10);
    TuneTo("torus", torus, 0.05, 0.49, seed + 10);
  }
}

TEST(SurfaceDensityTunerTest, BadOptionsAreRefused) {
  const SurfaceMesh sphere = MakeSurface(IcosphereMesh(1, 2));
  absl::StatusOr<SurfacePacking> initial = SampleSurfaceMaximalPoissonDisks(sphere, 0.1, 1);
  ASSERT_TRUE(initial.ok());
  TuningOptions options;
  options.target_density = 0.95;
  EXPECT_EQ(SurfaceDensityTuner::Create(sphere, *initial, options).status().code(),
            absl::StatusCode::kInvalidArgument);
  options.target_density = 0.7;
  options.phase = TuningPhase::kEjectVoidDiameter;  // lowers, towards a higher target
  EXPECT_EQ(SurfaceDensityTuner::Create(sphere, *initial, options).status().code(),
            absl::StatusCode::kInvalidArgument);
  options.phase = TuningPhase::kInjectCrystalGrowth;
  EXPECT_EQ(SurfaceDensityTuner::Create(sphere, *initial, options).status().code(),
            absl::StatusCode::kUnimplemented);
  options.phase = TuningPhase::kInjectVoidDiameter;
  options.max_attempts = 3;
  absl::StatusOr<SurfaceDensityTuner> tuner =
      SurfaceDensityTuner::Create(sphere, *initial, options);
  ASSERT_TRUE(tuner.ok()) << tuner.status();
  absl::StatusOr<TuningResult> result = tuner->RunToStop(RunControl());
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(result->stop, TuningStop::kBudgetExhausted);
  EXPECT_EQ(result->progress.attempts, 3);
}

}  // namespace
}  // namespace disktune

// Density tuning on surfaces (issue 13 item 4, the density phases): over several seeds on an
// icosphere and a torus, the tuner raises and lowers the density to the target (or saturates),
// each of the four phases saturates the right way, the packing verified conflict-free and maximal
// (at slice ends too) with its centres on the surface; bad options are refused.
#include "server/engine/nonobtuse/surface_density_tuner.h"

#include <chrono>
#include <cmath>
#include <numbers>
#include <optional>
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

// Tunes towards `target` (beyond what any phase reaches: it saturates) with `phase` (unset: the
// direction's phases in order), in slices of a few milliseconds, verifying the packing at the end
// of every tenth slice and at the end; the density reached.
double Saturate(const std::string& name, const SurfaceMesh& mesh, double r, double target,
                std::optional<TuningPhase> phase, uint64_t seed) {
  SCOPED_TRACE(absl::StrCat(name, " phase ",
                            phase.has_value() ? std::string(PhaseName(*phase)) : "unset", " seed ",
                            seed));
  absl::StatusOr<SurfacePacking> initial = SampleSurfaceMaximalPoissonDisks(mesh, r, seed);
  EXPECT_TRUE(initial.ok()) << initial.status();
  if (!initial.ok()) return 0;
  TuningOptions options;
  options.target_density = target;
  options.phase = phase;
  options.seed = seed;
  options.stall_window_min = 500;  // shorter windows: a quicker test, saturation a little short
  absl::StatusOr<SurfaceDensityTuner> tuner = SurfaceDensityTuner::Create(mesh, *initial, options);
  EXPECT_TRUE(tuner.ok()) << tuner.status();
  if (!tuner.ok()) return 0;
  const double start = tuner->progress().density;
  const auto verified = [&](const SurfacePacking& packing) {
    absl::StatusOr<SurfacePackingStats> stats = VerifySurfacePacking(mesh, packing);
    return stats.ok() && stats->stats.conflict_free && stats->stats.maximal;
  };
  std::optional<TuningResult> result;
  for (int slice = 0; !result.has_value(); ++slice) {
    absl::StatusOr<std::optional<TuningResult>> step =
        tuner->Run(RunControl(), RunControl::Clock::now() + std::chrono::milliseconds(5));
    EXPECT_TRUE(step.ok()) << step.status();
    if (!step.ok()) return 0;
    result = *step;
    if (!result.has_value() && slice % 10 == 0) {
      EXPECT_TRUE(verified(tuner->packing())) << "slice " << slice;
    }
  }
  const SurfacePacking tuned = tuner->packing();
  EXPECT_TRUE(verified(tuned));
  EXPECT_EQ(result->stop, TuningStop::kSaturated);
  EXPECT_EQ(result->progress.disk_count, static_cast<int64_t>(tuned.centres.size()));
  if (phase.has_value()) {
    EXPECT_EQ(result->progress.phase, *phase);
  }
  // The right way.
  if (target > start) {
    EXPECT_GT(result->progress.density, start + 0.02);
  } else {
    EXPECT_LT(result->progress.density, start - 0.02);
  }
  std::printf("%s %s seed %llu: density %.4f -> %.4f (%s), %zu -> %zu disks, %lld attempts\n",
              name.c_str(), phase.has_value() ? std::string(PhaseName(*phase)).c_str() : "unset",
              static_cast<unsigned long long>(seed), start, result->progress.density,
              std::string(TuningStopName(result->stop)).c_str(), initial->centres.size(),
              tuned.centres.size(), static_cast<long long>(result->progress.attempts));
  return result->progress.density;
}

// Each phase over seeds on two surfaces, to saturation: verified at slice ends and at the end,
// moving the right way. The new phases go beyond the single one there was each way: up,
// neighbour-repeller injection (alone or after void-diameter injection) beyond void-diameter
// injection (about 0.70 against 0.665 at ~900 and ~3000 disks, full windows); down,
// void-diameter ejection (alone or before neighbour-attractor ejection) beyond neighbour-attractor
// ejection (about 0.42 against 0.455).
// Every phase alone and the automatic order, both ways, over two seeds: the second phase of each
// direction goes beyond the first. One test a surface, so that ctest runs them side by side.
void ExpectEveryPhaseSaturatesTheRightWay(const char* name, const SurfaceMesh& mesh, double r) {
  for (const uint64_t seed : {1, 2}) {
    const double void_up = Saturate(name, mesh, r, 0.9, TuningPhase::kInjectVoidDiameter, seed);
    const double repel_up =
        Saturate(name, mesh, r, 0.9, TuningPhase::kInjectNeighborRepeller, seed);
    const double auto_up = Saturate(name, mesh, r, 0.9, std::nullopt, seed);
    const double sift_down = Saturate(name, mesh, r, 0.31, TuningPhase::kEjectVoidDiameter, seed);
    const double attract_down =
        Saturate(name, mesh, r, 0.31, TuningPhase::kEjectNeighborAttractor, seed);
    const double auto_down = Saturate(name, mesh, r, 0.31, std::nullopt, seed);
    std::printf("%s seed %llu: up %.4f / %.4f / %.4f, down %.4f / %.4f / %.4f\n", name,
                static_cast<unsigned long long>(seed), void_up, repel_up, auto_up, sift_down,
                attract_down, auto_down);
    EXPECT_GT(repel_up, void_up + 0.01);
    EXPECT_GT(auto_up, void_up + 0.01);
    EXPECT_LT(sift_down, attract_down - 0.01);
    EXPECT_LT(auto_down, attract_down - 0.01);
  }
}

TEST(SurfaceDensityTunerTest, EveryPhaseSaturatesVerifiedTheRightWayOnASphere) {
  ExpectEveryPhaseSaturatesTheRightWay("icosphere", MakeSurface(IcosphereMesh(1, 3)), 0.2);
}

TEST(SurfaceDensityTunerTest, EveryPhaseSaturatesVerifiedTheRightWayOnATorus) {
  ExpectEveryPhaseSaturatesTheRightWay("torus", MakeSurface(TorusMesh(1, 0.4, 48, 24)), 0.16);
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

// Non-obtuse tuning on surfaces (issue 13 item 4): over several seeds on an icosphere, a torus and
// the elephant, the tuned packing is verified conflict-free and maximal with its centres on the
// surface, it has fewer obtuse triangles than before (on these, none), and the figures the tuner
// reports are those of the restricted Delaunay mesh recomputed from the tuned centres; on a thin
// slab (cells cut by the thin-part rule) the live mesh is the built one and none is left.
#include "server/engine/nonobtuse/surface_non_obtuse_tuner.h"

#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "server/engine/geometry/tolerance.h"
#include "server/engine/mesh/restricted_delaunay_mesh.h"
#include "server/engine/packing/surface_packing_verifier.h"
#include "server/engine/sampling/surface_mps.h"
#include "tests/engine/surface_model_test_util.h"
#include "tests/engine/surface_test_util.h"

namespace disktune {
namespace {

// The radius that gives an MPS of about `disks` disks on `mesh`.
double RadiusFor(const SurfaceMesh& mesh, double disks) {
  const double r0 = 0.01 * mesh.bounding_box().Diagonal();
  return r0 * std::sqrt(EstimateSurfaceMpsDiskCount(mesh, r0) / disks);
}

// Every centre lies on its input triangle.
void ExpectOnSurface(const SurfaceMesh& mesh, const SurfacePacking& packing) {
  ASSERT_EQ(packing.centres.size(), packing.triangles.size());
  for (size_t i = 0; i < packing.centres.size(); ++i) {
    const Point3 p = packing.centres[i];
    const Triangle3 t = mesh.triangle(packing.triangles[i]);
    ASSERT_LE(Distance(p, ClosestPointOnTriangle(p, t)), 1e-9 * packing.radius) << "centre " << i;
  }
}

void TuneAndCheck(const std::string& name, const SurfaceMesh& mesh, double disks, uint64_t seed) {
  SCOPED_TRACE(absl::StrCat(name, " seed ", seed));
  const double r = RadiusFor(mesh, disks);
  absl::StatusOr<SurfacePacking> initial = SampleSurfaceMaximalPoissonDisks(mesh, r, seed);
  ASSERT_TRUE(initial.ok()) << initial.status();
  absl::StatusOr<SurfaceTriangleMesh> before = RestrictedDelaunayMesh(mesh, *initial);
  ASSERT_TRUE(before.ok()) << before.status();
  const MeshQuality q0 = SurfaceMeshQuality(*before, r);
  ASSERT_GT(q0.obtuse_count, 0);

  NonObtuseOptions options;
  options.seed = seed;
  absl::StatusOr<SurfaceNonObtuseTuner> tuner =
      SurfaceNonObtuseTuner::Create(mesh, *initial, options);
  ASSERT_TRUE(tuner.ok()) << tuner.status();
  EXPECT_EQ(tuner->progress().obtuse_count, q0.obtuse_count);
  absl::StatusOr<SurfaceNonObtuseResult> result = tuner->RunToStop(RunControl());
  ASSERT_TRUE(result.ok()) << result.status();
  const SurfacePacking tuned = tuner->packing();

  absl::StatusOr<SurfacePackingStats> stats = VerifySurfacePacking(mesh, tuned);
  ASSERT_TRUE(stats.ok()) << stats.status();
  EXPECT_TRUE(stats->stats.conflict_free);
  EXPECT_TRUE(stats->stats.maximal) << "max gap ratio " << stats->stats.max_gap_ratio;
  ExpectOnSurface(mesh, tuned);

  absl::StatusOr<SurfaceTriangleMesh> after = RestrictedDelaunayMesh(mesh, tuned);
  ASSERT_TRUE(after.ok()) << after.status();
  const MeshQuality q1 = SurfaceMeshQuality(*after, r);
  EXPECT_EQ(result->initial_quality.obtuse_count, q0.obtuse_count);
  EXPECT_EQ(result->final_quality.obtuse_count, q1.obtuse_count);
  EXPECT_EQ(result->final_quality.triangle_count, q1.triangle_count);
  EXPECT_EQ(result->final_quality.vertex_count, static_cast<int64_t>(tuned.centres.size()));
  EXPECT_EQ(result->progress.disk_count, static_cast<int64_t>(tuned.centres.size()));
  EXPECT_LT(q1.obtuse_count, q0.obtuse_count);
  EXPECT_EQ(result->stop == NonObtuseStop::kNonObtuse, q1.obtuse_count == 0) << result->reason;
  // The live count the tuner kept agrees with the recomputed mesh.
  EXPECT_EQ(result->progress.obtuse_count, q1.obtuse_count);
  std::printf(
      "%s seed %llu: %zu -> %zu vertices (%+.1f %%), obtuse %lld -> %lld, max angle "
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

TEST(SurfaceNonObtuseTunerTest, IcosphereEndsVerifiedWithFewerObtuse) {
  const SurfaceMesh mesh = MakeSurface(IcosphereMesh(1, 3));
  for (const uint64_t seed : {1, 2, 3}) TuneAndCheck("icosphere", mesh, 800, seed);
}

TEST(SurfaceNonObtuseTunerTest, TorusEndsVerifiedWithFewerObtuse) {
  const SurfaceMesh mesh = MakeSurface(TorusMesh(1, 0.4, 48, 24));
  for (const uint64_t seed : {4, 5}) TuneAndCheck("torus", mesh, 1200, seed);
}

TEST(SurfaceNonObtuseTunerTest, ElephantEndsVerifiedWithFewerObtuse) {
  const SurfaceMesh mesh = ReadModel("elephant.off");
  for (const uint64_t seed : {7, 8, 9}) TuneAndCheck("elephant", mesh, 5000, seed);
}

// A thin slab (its top and bottom closer than the disks' spacing): the restricted Voronoi cells
// reach across it, and only the piece connected to each centre is its cell (the thin-part rule of
// the restricted Delaunay mesh). The tuner's live mesh must be the one RestrictedDelaunayMesh
// builds: its obtuse count after the first attempt is the built mesh's, and the tuning ends with
// none left on the built mesh.
void TuneThinSlab(uint64_t seed) {
  SCOPED_TRACE(absl::StrCat("thin slab seed ", seed));
  const double r = 0.05;
  const SurfaceMesh mesh = MakeSurface(BoxMesh({1, 1, 0.9 * r}, {8, 8, 1}));
  absl::StatusOr<SurfacePacking> initial = SampleSurfaceMaximalPoissonDisks(mesh, r, seed);
  ASSERT_TRUE(initial.ok()) << initial.status();
  absl::StatusOr<SurfaceTriangleMesh> before = RestrictedDelaunayMesh(mesh, *initial);
  ASSERT_TRUE(before.ok()) << before.status();
  NonObtuseOptions options;
  options.seed = seed;
  absl::StatusOr<SurfaceNonObtuseTuner> tuner =
      SurfaceNonObtuseTuner::Create(mesh, *initial, options);
  ASSERT_TRUE(tuner.ok()) << tuner.status();
  absl::StatusOr<std::optional<SurfaceNonObtuseResult>> slice =
      tuner->Run(RunControl(), RunControl::Clock::now());
  ASSERT_TRUE(slice.ok());
  absl::StatusOr<SurfaceTriangleMesh> now = RestrictedDelaunayMesh(mesh, tuner->packing());
  ASSERT_TRUE(now.ok()) << now.status();
  EXPECT_EQ(tuner->progress().obtuse_count, SurfaceMeshQuality(*now, r).obtuse_count);
  absl::StatusOr<SurfaceNonObtuseResult> result = tuner->RunToStop(RunControl());
  ASSERT_TRUE(result.ok()) << result.status();
  const SurfacePacking tuned = tuner->packing();
  absl::StatusOr<SurfacePackingStats> stats = VerifySurfacePacking(mesh, tuned);
  ASSERT_TRUE(stats.ok()) << stats.status();
  EXPECT_TRUE(stats->stats.conflict_free);
  EXPECT_TRUE(stats->stats.maximal) << "max gap ratio " << stats->stats.max_gap_ratio;
  ExpectOnSurface(mesh, tuned);
  absl::StatusOr<SurfaceTriangleMesh> after = RestrictedDelaunayMesh(mesh, tuned);
  ASSERT_TRUE(after.ok()) << after.status();
  EXPECT_EQ(SurfaceMeshQuality(*after, r).obtuse_count, 0) << result->reason;
  EXPECT_EQ(result->stop, NonObtuseStop::kNonObtuse) << result->reason;
  std::printf("thin slab seed %llu: %zu -> %zu vertices, obtuse %lld -> %lld, %lld passes\n",
              static_cast<unsigned long long>(seed), initial->centres.size(), tuned.centres.size(),
              static_cast<long long>(SurfaceMeshQuality(*before, r).obtuse_count),
              static_cast<long long>(SurfaceMeshQuality(*after, r).obtuse_count),
              static_cast<long long>(result->progress.passes));
}

TEST(SurfaceNonObtuseTunerTest, ThinSlabTunedOnTheMeshGetMeshBuilds) {
  for (const uint64_t seed : {1, 2, 3}) TuneThinSlab(seed);
}

// On a torus, and on a thin slab (the thin-part rule's exclusions carried between slices).
void ExpectSliceIndependent(const SurfaceMesh& mesh, double r, int64_t max_attempts) {
  absl::StatusOr<SurfacePacking> initial = SampleSurfaceMaximalPoissonDisks(mesh, r, 21);
  ASSERT_TRUE(initial.ok());
  NonObtuseOptions options;
  options.seed = 5;
  options.max_attempts = max_attempts;
  absl::StatusOr<SurfaceNonObtuseTuner> whole =
      SurfaceNonObtuseTuner::Create(mesh, *initial, options);
  absl::StatusOr<SurfaceNonObtuseTuner> sliced =
      SurfaceNonObtuseTuner::Create(mesh, *initial, options);
  ASSERT_TRUE(whole.ok() && sliced.ok());
  ASSERT_TRUE(whole->RunToStop(RunControl()).ok());
  // Slices that end at once: one attempt each.
  for (int k = 0;; ++k) {
    ASSERT_LT(k, 100000);
    absl::StatusOr<std::optional<SurfaceNonObtuseResult>> slice =
        sliced->Run(RunControl(), RunControl::Clock::now());
    ASSERT_TRUE(slice.ok());
    if (slice->has_value()) break;
  }
  const SurfacePacking a = whole->packing(), b = sliced->packing();
  ASSERT_EQ(a.centres.size(), b.centres.size());
  for (size_t i = 0; i < a.centres.size(); ++i) {
    ASSERT_EQ(a.centres[i], b.centres[i]) << i;
    ASSERT_EQ(a.triangles[i], b.triangles[i]) << i;
  }
  EXPECT_EQ(whole->progress().attempts, sliced->progress().attempts);
}

TEST(SurfaceNonObtuseTunerTest, DeterministicBySeedWhateverTheSlices) {
  const SurfaceMesh torus = MakeSurface(TorusMesh(1, 0.4, 48, 24));
  ExpectSliceIndependent(torus, RadiusFor(torus, 1000), 0);
  ExpectSliceIndependent(MakeSurface(BoxMesh({1, 1, 0.045}, {8, 8, 1})), 0.05, 60);
}

TEST(SurfaceNonObtuseTunerTest, SlicesAndBudgetsStopCleanly) {
  const SurfaceMesh mesh = MakeSurface(IcosphereMesh(1, 3));
  absl::StatusOr<SurfacePacking> initial =
      SampleSurfaceMaximalPoissonDisks(mesh, RadiusFor(mesh, 800), 11);
  ASSERT_TRUE(initial.ok());
  NonObtuseOptions options;
  options.max_attempts = 40;
  absl::StatusOr<SurfaceNonObtuseTuner> tuner =
      SurfaceNonObtuseTuner::Create(mesh, *initial, options);
  ASSERT_TRUE(tuner.ok()) << tuner.status();
  // A slice that ends at once still makes an attempt, then returns with nothing decided.
  absl::StatusOr<std::optional<SurfaceNonObtuseResult>> slice =
      tuner->Run(RunControl(), RunControl::Clock::now());
  ASSERT_TRUE(slice.ok());
  EXPECT_FALSE(slice->has_value());
  // The live count (the pass's, updated by each kept operation) is the recomputed mesh's.
  absl::StatusOr<SurfaceTriangleMesh> now = RestrictedDelaunayMesh(mesh, tuner->packing());
  ASSERT_TRUE(now.ok()) << now.status();
  EXPECT_EQ(tuner->progress().obtuse_count, SurfaceMeshQuality(*now, initial->radius).obtuse_count);
  absl::StatusOr<SurfaceNonObtuseResult> result = tuner->RunToStop(RunControl());
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(result->stop, NonObtuseStop::kBudgetExhausted);
  EXPECT_EQ(result->progress.attempts, 40);
  absl::StatusOr<SurfacePackingStats> stats = VerifySurfacePacking(mesh, tuner->packing());
  ASSERT_TRUE(stats.ok());
  EXPECT_TRUE(stats->stats.conflict_free && stats->stats.maximal);

  NonObtuseOptions bad;
  bad.max_attempts = -1;
  EXPECT_EQ(SurfaceNonObtuseTuner::Create(mesh, *initial, bad).status().code(),
            absl::StatusCode::kInvalidArgument);
  SurfacePacking few = *initial;
  few.centres.resize(2);
  few.triangles.resize(2);
  EXPECT_EQ(SurfaceNonObtuseTuner::Create(mesh, few, {}).status().code(),
            absl::StatusCode::kFailedPrecondition);
}

}  // namespace
}  // namespace disktune

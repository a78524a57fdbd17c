// Surface sessions through the service (issue 13): create on meshes built here, the verified
// figures in Create, GetSession, ListSessions and GetStats, StreamPoints with z, non-obtuse Tune,
// GetMesh's comparison with the initial centres, Analyze (g(r), local psi6, no spectrum), and bad
// meshes refused with the place and nothing stored.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <numbers>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/engine/surface_test_util.h"
#include "tests/service/test_server.h"

namespace disktune {
namespace {

using ::testing::HasSubstr;

v1::CreateSessionRequest SurfaceRequest(const RawMesh& mesh, double radius, const std::string& id,
                                        uint64_t seed = 3) {
  v1::CreateSessionRequest request = TorusRequest(1, radius, id, seed);
  v1::SurfaceMesh* surface = request.mutable_session()->mutable_domain()->mutable_surface_mesh();
  for (const Point3& p : mesh.vertices) {
    for (const double c : {p.x, p.y, p.z}) surface->add_vertex_coordinates(c);
  }
  for (const MeshTriangle& t : mesh.triangles) {
    for (const int32_t i : t) surface->add_triangle_indices(i);
  }
  return request;
}

void ExpectVerified(const v1::PackingStats& stats) {
  EXPECT_GT(stats.disk_count(), 10);
  EXPECT_TRUE(stats.conflict_free());
  EXPECT_TRUE(stats.maximal());
  EXPECT_GE(stats.min_distance_ratio(), 1);
  EXPECT_LE(stats.max_gap_ratio(), 1 + 1e-9);
  EXPECT_GT(stats.density(), 0.4);
  EXPECT_LT(stats.density(), 0.7);
  EXPECT_EQ(stats.revision(), 1);
}

TEST(SurfaceSessionTest, CreateGetStatsListAndStreamPoints) {
  TestServer server;
  const RawMesh torus = TorusMesh(1, 0.4, 24, 12);
  const SurfaceMesh mesh = MakeSurface(torus);
  for (const auto& [id, raw, r] :
       {std::tuple{"cube", CubeMesh(2), 0.1}, std::tuple{"torus", torus, 0.05},
        std::tuple{"patch", SquarePatchMesh(1, 3), 0.05}}) {
    SCOPED_TRACE(id);
    v1::Session created;
    ASSERT_TRUE(server.Create(SurfaceRequest(raw, r, id), &created).ok());
    EXPECT_EQ(created.name(), std::string("sessions/") + id);
    EXPECT_EQ(created.storage_state(), v1::STORAGE_STATE_MEMORY);
    EXPECT_EQ(created.seed(), 3u);
    ExpectVerified(created.stats());
    v1::Session got;
    ASSERT_TRUE(server.Get(created.name(), &got).ok());
    ExpectVerified(got.stats());
    EXPECT_EQ(got.stats().disk_count(), created.stats().disk_count());
    EXPECT_EQ(got.domain().surface_mesh().triangle_indices_size(),
              3 * static_cast<int>(raw.triangles.size()));
    v1::PackingStats stats;
    ASSERT_TRUE(server.Stats(created.name(), &stats).ok());
    ExpectVerified(stats);
    EXPECT_EQ(stats.max_gap_z(), created.stats().max_gap_z());
  }
  v1::ListSessionsResponse list;
  ASSERT_TRUE(server.List(0, "", &list).ok());
  EXPECT_EQ(list.sessions_size(), 3);

  // The torus's points: 3D, on the surface, conflict-free.
  std::vector<v1::PointsChunk> chunks;
  ASSERT_TRUE(server.Points("sessions/torus", &chunks).ok());
  std::vector<Point3> points;
  for (const v1::PointsChunk& chunk : chunks) {
    ASSERT_EQ(3 * chunk.z_size(), chunk.xyr_size());
    for (int i = 0; i < chunk.z_size(); ++i) {
      points.push_back({chunk.xyr(3 * i), chunk.xyr(3 * i + 1), chunk.z(i)});
      EXPECT_EQ(chunk.xyr(3 * i + 2), 0.05);
    }
  }
  v1::PackingStats stats;
  ASSERT_TRUE(server.Stats("sessions/torus", &stats).ok());
  ASSERT_EQ(static_cast<int64_t>(points.size()), stats.disk_count());
  bool any_z = false;
  for (size_t i = 0; i < points.size(); ++i) {
    any_z = any_z || std::abs(points[i].z) > 0.1;
    double nearest = 1e300;
    for (int64_t t = 0; t < mesh.triangle_count(); ++t) {
      nearest = std::min(nearest,
                         Distance(points[i], ClosestPointOnTriangle(points[i], mesh.triangle(t))));
    }
    EXPECT_LT(nearest, 1e-12);
    for (size_t j = i + 1; j < points.size(); ++j) EXPECT_GE(Distance(points[i], points[j]), 0.05);
  }
  EXPECT_TRUE(any_z);

  // Same seed, same points.
  v1::Session again;
  ASSERT_TRUE(server.Create(SurfaceRequest(torus, 0.05, "torus-again"), &again).ok());
  std::vector<v1::PointsChunk> again_chunks;
  ASSERT_TRUE(server.Points("sessions/torus-again", &again_chunks).ok());
  ASSERT_EQ(again_chunks.size(), chunks.size());
  for (size_t k = 0; k < chunks.size(); ++k) {
    EXPECT_EQ(std::vector<double>(chunks[k].z().begin(), chunks[k].z().end()),
              std::vector<double>(again_chunks[k].z().begin(), again_chunks[k].z().end()));
  }
  ASSERT_TRUE(server.Delete("sessions/torus-again").ok());
  ASSERT_TRUE(server.Delete("sessions/cube").ok());
  EXPECT_EQ(server.Get("sessions/cube", &again).error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST(SurfaceSessionTest, DensityTuneReachesTheTargetAndAnalyzeServesTheSurfaceFigures) {
  TestServer server;
  v1::Session created;
  ASSERT_TRUE(server.Create(SurfaceRequest(CubeMesh(), 0.1, "cube"), &created).ok());
  for (const double target : {0.6, 0.5}) {
    SCOPED_TRACE(target);
    std::vector<v1::TuneProgress> progress;
    ASSERT_TRUE(server.Tune(TuneRequestFor("sessions/cube", target), &progress).ok());
    const v1::TuneProgress& last = progress.back();
    EXPECT_TRUE(last.done());
    EXPECT_EQ(last.stop_reason(), v1::STOP_REASON_TARGET_REACHED);
    // The direction's phases in order: void-diameter first, then neighbour repeller / attractor.
    if (target > 0.55) {
      EXPECT_TRUE(last.phase() == v1::TUNE_PHASE_INJECT_VOID_DIAMETER ||
                  last.phase() == v1::TUNE_PHASE_INJECT_NEIGHBOR_REPELLER)
          << last.phase();
    } else {
      EXPECT_TRUE(last.phase() == v1::TUNE_PHASE_EJECT_VOID_DIAMETER ||
                  last.phase() == v1::TUNE_PHASE_EJECT_NEIGHBOR_ATTRACTOR)
          << last.phase();
    }
    EXPECT_TRUE(last.stats().conflict_free() && last.stats().maximal());
    // Within a disk's worth (pi r^2 / 4 over the cube's area 6, 0.0013), or a few for the disks
    // an injection's fill may add at once.
    EXPECT_NEAR(last.stats().density(), target, 0.01);
    v1::PackingStats stats;
    ASSERT_TRUE(server.Stats("sessions/cube", &stats).ok());
    EXPECT_EQ(stats.revision(), last.stats().revision());
    EXPECT_EQ(stats.disk_count(), last.stats().disk_count());
  }
  // Each of the four surface phases named, in its direction.
  for (const auto& [target, phase] : std::vector<std::pair<double, v1::TunePhase>>{
           {0.58, v1::TUNE_PHASE_INJECT_NEIGHBOR_REPELLER},
           {0.6, v1::TUNE_PHASE_INJECT_VOID_DIAMETER},
           {0.52, v1::TUNE_PHASE_EJECT_VOID_DIAMETER},
           {0.48, v1::TUNE_PHASE_EJECT_NEIGHBOR_ATTRACTOR}}) {
    SCOPED_TRACE(absl::StrCat(target, " ", v1::TunePhase_Name(phase)));
    v1::TuneRequest request = TuneRequestFor("sessions/cube", target);
    request.set_phase(phase);
    std::vector<v1::TuneProgress> progress;
    ASSERT_TRUE(server.Tune(request, &progress).ok());
    const v1::TuneProgress& last = progress.back();
    EXPECT_TRUE(last.done());
    EXPECT_EQ(last.stop_reason(), v1::STOP_REASON_TARGET_REACHED);
    EXPECT_EQ(last.phase(), phase);
    EXPECT_TRUE(last.stats().conflict_free() && last.stats().maximal());
    EXPECT_NEAR(last.stats().density(), target, 0.01);
  }
  v1::PackingStats tuned;
  ASSERT_TRUE(server.Stats("sessions/cube", &tuned).ok());
  // Crystal growth is not carried to surfaces.
  v1::TuneRequest crystal = TuneRequestFor("sessions/cube", 0.7);
  crystal.set_phase(v1::TUNE_PHASE_INJECT_CRYSTAL_GROWTH);
  std::vector<v1::TuneProgress> progress;
  EXPECT_STATUS(server.Tune(crystal, &progress), grpc::StatusCode::UNIMPLEMENTED,
                "crystal growth is not carried to surfaces");
  {
    grpc::ClientContext context;
    v1::AnalyzeRequest request;
    request.set_name("sessions/cube");
    request.set_include_fibre_descriptors(true);
    request.set_include_spectrum_image(true);
    v1::Analysis analysis;
    ASSERT_TRUE(server.stub().Analyze(&context, request, &analysis).ok());
    EXPECT_EQ(analysis.revision(), tuned.revision());
    EXPECT_EQ(analysis.disk_count(), tuned.disk_count());
    // A closed surface: g(r) around every disk, 0 below the conflict distance.
    EXPECT_EQ(analysis.rdf_reference_count(), tuned.disk_count());
    ASSERT_EQ(analysis.rdf_value_size(), 100);
    for (int k = 0; k < analysis.rdf_value_size(); ++k) {
      if ((analysis.rdf_distance(k) + 0.02) * analysis.rdf_hex_spacing() <= 0.1) {
        EXPECT_EQ(analysis.rdf_value(k), 0) << k;
      }
    }
    EXPECT_GT(analysis.psi6_mean_local(), 0);
    EXPECT_LT(analysis.psi6_mean_local(), 1);
    EXPECT_EQ(analysis.psi6_global(), 0);
    EXPECT_THAT(analysis.psi6_global_unavailable_reason(), HasSubstr("tangent plane"));
    EXPECT_EQ(analysis.frequency_size(), 0);
    EXPECT_EQ(analysis.spectrum_image_size(), 0);
    EXPECT_THAT(analysis.spectrum_unavailable_reason(), HasSubstr("surface"));
    EXPECT_THAT(analysis.fibre_descriptors_unavailable_reason(), HasSubstr("torus"));
    EXPECT_FALSE(analysis.has_fibre_descriptors());
  }
  {
    // Bad input and a reach past the cube's diagonal.
    grpc::ClientContext context;
    v1::AnalyzeRequest request;
    request.set_name("sessions/cube");
    request.set_rdf_bins(-1);
    v1::Analysis analysis;
    EXPECT_STATUS(server.stub().Analyze(&context, request, &analysis),
                  grpc::StatusCode::INVALID_ARGUMENT, "rdf_bins");
    grpc::ClientContext far_context;
    request.set_rdf_bins(0);
    request.set_rdf_max_distance(1000);
    EXPECT_STATUS(server.stub().Analyze(&far_context, request, &analysis),
                  grpc::StatusCode::FAILED_PRECONDITION, "bounding-box diagonal");
  }
  // The session is intact.
  v1::PackingStats stats;
  ASSERT_TRUE(server.Stats("sessions/cube", &stats).ok());
  EXPECT_EQ(stats.disk_count(), tuned.disk_count());
  EXPECT_EQ(stats.revision(), tuned.revision());
}

TEST(SurfaceSessionTest, NonObtuseTuneEndsVerifiedAndGetMeshAgrees) {
  TestServer server;
  for (const uint64_t seed : {3, 4}) {
    SCOPED_TRACE(seed);
    const std::string id = seed == 3 ? "sphere" : "torus";
    const RawMesh raw = seed == 3 ? IcosphereMesh(1, 3) : TorusMesh(1, 0.4, 48, 24);
    v1::Session created;
    ASSERT_TRUE(server.Create(SurfaceRequest(raw, 0.07, id, seed), &created).ok());
    const std::string name = created.name();
    std::vector<v1::MeshChunk> before;
    ASSERT_TRUE(server.Mesh(name, &before).ok());
    const int64_t obtuse_before = before[0].quality().obtuse_count();
    ASSERT_GT(obtuse_before, 0);
    // Before any tuning the state is the reference: nothing changed.
    const int64_t created_count = created.stats().disk_count();
    const v1::ReferenceComparison& untouched = before[0].reference();
    EXPECT_EQ(untouched.initial_vertex_count(), created_count);
    EXPECT_EQ(untouched.vertex_count(), created_count);
    EXPECT_EQ(untouched.vertex_count_change_percent(), 0);
    EXPECT_EQ(untouched.hausdorff_percent(), 0);
    EXPECT_EQ(untouched.rms_percent(), 0);
    EXPECT_EQ(untouched.directed_hausdorff_percent(), 0);

    v1::TuneRequest request;
    request.set_name(name);
    request.set_objective(v1::TUNE_OBJECTIVE_NON_OBTUSE);
    std::vector<v1::TuneProgress> messages;
    ASSERT_TRUE(server.Tune(request, &messages).ok());
    ASSERT_FALSE(messages.empty());
    const v1::TuneProgress& last = messages.back();
    EXPECT_TRUE(last.done());
    EXPECT_EQ(last.phase(), v1::TUNE_PHASE_NON_OBTUSE);
    EXPECT_TRUE(last.stats().conflict_free());
    EXPECT_TRUE(last.stats().maximal());
    EXPECT_GT(last.stats().revision(), 1);
    EXPECT_EQ(last.stats().revision(), last.revision());
    const v1::NonObtuseProgress& n = last.non_obtuse();
    EXPECT_EQ(n.initial_quality().obtuse_count(), obtuse_before);
    EXPECT_LT(n.quality().obtuse_count(), obtuse_before);
    EXPECT_EQ(n.obtuse_left_xy_size(), 0);
    EXPECT_EQ(n.obtuse_left_xyz_size(), 9 * n.quality().obtuse_count());
    EXPECT_EQ(last.stop_reason() == v1::STOP_REASON_NON_OBTUSE, n.quality().obtuse_count() == 0)
        << last.stop_detail();
    for (const v1::TuneProgress& m : messages) {
      EXPECT_LE(m.revision(), last.revision());
    }

    // The session now holds the tuned revision: its stats, points and mesh agree.
    v1::PackingStats stats;
    ASSERT_TRUE(server.Stats(name, &stats).ok());
    EXPECT_EQ(stats.revision(), last.revision());
    EXPECT_EQ(stats.disk_count(), last.stats().disk_count());
    EXPECT_TRUE(stats.conflict_free() && stats.maximal());
    std::vector<v1::MeshChunk> after;
    ASSERT_TRUE(server.Mesh(name, &after).ok());
    EXPECT_EQ(after[0].revision(), last.revision());
    EXPECT_EQ(after[0].vertex_count(), stats.disk_count());
    EXPECT_EQ(after[0].quality().obtuse_count(), n.quality().obtuse_count());
    EXPECT_EQ(after[0].quality().triangle_count(), n.quality().triangle_count());
    EXPECT_LE(after[0].quality().max_angle_deg(), n.quality().max_angle_deg());
    // Table 3's columns against the created packing, 3D distances in % of the diagonal.
    const v1::ReferenceComparison& tuned = after[0].reference();
    EXPECT_EQ(tuned.initial_vertex_count(), created_count);
    EXPECT_EQ(tuned.vertex_count(), stats.disk_count());
    EXPECT_NEAR(tuned.vertex_count_change_percent(),
                100.0 * static_cast<double>(stats.disk_count() - created_count) /
                    static_cast<double>(created_count),
                1e-9);
    EXPECT_GT(tuned.hausdorff_percent(), 0);
    EXPECT_GT(tuned.rms_percent(), 0);
    EXPECT_GT(tuned.directed_hausdorff_percent(), 0);
    EXPECT_LE(tuned.directed_hausdorff_percent(), tuned.hausdorff_percent());
    EXPECT_LE(tuned.directed_rms_percent(), tuned.hausdorff_percent());
    // No centre moves farther than a few disk spacings (r = 0.07 on a box of diagonal about 3.5
    // or 4.1: 2 %).
    EXPECT_LT(tuned.hausdorff_percent(), 10);
    std::vector<v1::PointsChunk> points;
    ASSERT_TRUE(server.Points(name, &points).ok());
    ASSERT_FALSE(points.empty());
    EXPECT_EQ(points[0].total(), stats.disk_count());
    EXPECT_EQ(points[0].revision(), last.revision());
  }
}

TEST(SurfaceSessionTest, NonObtuseTuneStopsAtTheDeadlineWithEveryRevisionVerified) {
  TestServer server;
  v1::Session created;
  ASSERT_TRUE(server.Create(SurfaceRequest(IcosphereMesh(1, 3), 0.018, "big"), &created).ok());
  v1::TuneRequest request;
  request.set_name("sessions/big");
  request.set_objective(v1::TUNE_OBJECTIVE_NON_OBTUSE);
  // Readers beside the Tune see verified revisions that only go up.
  std::atomic<bool> tuning{true};
  std::vector<v1::PackingStats> seen;
  std::thread reader([&] {
    while (tuning.load()) {
      v1::PackingStats stats;
      if (server.Stats("sessions/big", &stats).ok()) seen.push_back(stats);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  std::vector<v1::TuneProgress> messages;
  // 6 s: the tuner's first slice (its live mesh, then at least 250 ms of work, verified and
  // stored) took over 3 s twice on a machine loaded by builds, leaving no revision past the
  // first; the whole tuning takes longer than 6 s even on a quiet one, so the deadline ends it.
  const grpc::Status status = server.Tune(request, &messages, std::chrono::milliseconds(6000));
  tuning.store(false);
  reader.join();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << status.error_message();
  ASSERT_FALSE(seen.empty());
  for (size_t k = 0; k < seen.size(); ++k) {
    EXPECT_TRUE(seen[k].conflict_free() && seen[k].maximal()) << "revision " << seen[k].revision();
    if (k > 0) {
      EXPECT_GE(seen[k].revision(), seen[k - 1].revision());
    }
  }
  v1::PackingStats stats;
  ASSERT_TRUE(server.Stats("sessions/big", &stats).ok());
  EXPECT_TRUE(stats.conflict_free() && stats.maximal());
  EXPECT_GT(stats.revision(), 1);
  std::vector<v1::MeshChunk> mesh;
  ASSERT_TRUE(server.Mesh("sessions/big", &mesh).ok());
  EXPECT_EQ(mesh[0].revision(), stats.revision());
  EXPECT_EQ(mesh[0].vertex_count(), stats.disk_count());
  // A budget ends it with a final message instead.
  v1::TuneRequest budgeted = request;
  budgeted.set_max_attempts(10);
  // The client's deadline fires first; the server ends the cut Tune at its next check (a slice
  // and its verification later, longer on a loaded machine) and answers ABORTED until then.
  grpc::Status budgeted_status;
  for (int wait = 0; wait < 100; ++wait) {
    messages.clear();
    budgeted_status = server.Tune(budgeted, &messages);
    if (budgeted_status.error_code() != grpc::StatusCode::ABORTED) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(budgeted_status.ok()) << budgeted_status.error_message();
  EXPECT_EQ(messages.back().stop_reason(), v1::STOP_REASON_BUDGET_EXHAUSTED);
  EXPECT_EQ(messages.back().attempts(), 10);
  EXPECT_TRUE(messages.back().stats().conflict_free() && messages.back().stats().maximal());
}

TEST(SurfaceSessionTest, GetMeshIsTheRestrictedDelaunayTriangulation) {
  TestServer server;
  const RawMesh sphere = IcosphereMesh(1, 3);
  v1::Session created;
  ASSERT_TRUE(server.Create(SurfaceRequest(sphere, 0.1, "sphere"), &created).ok());
  std::vector<v1::MeshChunk> chunks;
  ASSERT_TRUE(server.Mesh("sessions/sphere", &chunks).ok());
  ASSERT_FALSE(chunks.empty());
  const v1::MeshChunk& first = chunks[0];
  const int64_t n = created.stats().disk_count();
  EXPECT_EQ(first.vertex_count(), n);
  EXPECT_EQ(first.period(), 0);
  EXPECT_EQ(first.revision(), 1);
  // A closed surface of Euler characteristic 2: 2 N - 4 triangles, 3 N - 6 edges.
  EXPECT_EQ(first.triangle_count(), 2 * n - 4);
  EXPECT_EQ(first.quality().edge_count(), 3 * n - 6);
  EXPECT_EQ(first.quality().boundary_edge_count(), 0);
  EXPECT_GT(first.quality().min_angle_deg(), 10);
  EXPECT_LT(first.quality().max_angle_deg(), 150);
  EXPECT_LE(first.quality().max_edge_length(), 0.2 * (1 + 1e-9));
  int64_t indices = 0;
  for (const v1::MeshChunk& chunk : chunks) {
    for (const int32_t v : chunk.triangles()) {
      EXPECT_GE(v, 0);
      EXPECT_LT(v, n);
    }
    indices += chunk.triangles_size();
  }
  EXPECT_EQ(indices, 3 * first.triangle_count());

  // Too coarse for a torus: refused, saying so.
  ASSERT_TRUE(
      server.Create(SurfaceRequest(TorusMesh(1, 0.4, 24, 12), 1.5, "coarse"), &created).ok());
  chunks.clear();
  EXPECT_STATUS(server.Mesh("sessions/coarse", &chunks), grpc::StatusCode::FAILED_PRECONDITION,
                "sessions/coarse: the sampling is too coarse for this surface");
}

// r(v) = r0 (1 + k (z - zmin) / (zmax - zmin)) as a per_vertex sizing.
v1::CreateSessionRequest VariableRequest(const RawMesh& mesh, double r0, double k,
                                         const std::string& id, uint64_t seed = 3) {
  v1::CreateSessionRequest request = SurfaceRequest(mesh, 1, id, seed);
  double lo = 1e300, hi = -1e300;
  for (const Point3& p : mesh.vertices) lo = std::min(lo, p.z), hi = std::max(hi, p.z);
  v1::PerVertexSizing* sizing = request.mutable_session()->mutable_sizing()->mutable_per_vertex();
  for (const Point3& p : mesh.vertices) sizing->add_radii(r0 * (1 + k * (p.z - lo) / (hi - lo)));
  return request;
}

// GetMesh (with its reference comparison) and Analyze on a surface reserve their memory first:
// refused while the budget is taken, served and released once it is back.
TEST(SurfaceSessionTest, MeshAndAnalyzeAreRefusedWhenTheBudgetIsTaken) {
  ServerOptions options = TestServer::DefaultOptions();
  options.max_memory_bytes = 64 << 20;
  TestServer server(options);
  v1::Session created;
  ASSERT_TRUE(server.Create(SurfaceRequest(IcosphereMesh(1, 3), 0.05, "sphere"), &created).ok());
  const int64_t held = server.service().memory_in_use();
  absl::StatusOr<MemoryBudget::Reservation> other =
      server.mutable_service().memory_budget().Reserve(
          static_cast<double>((64 << 20) - held - (64 << 10)), "the test");
  ASSERT_TRUE(other.ok());
  const auto analyze = [&] {
    grpc::ClientContext context;
    v1::AnalyzeRequest request;
    request.set_name("sessions/sphere");
    v1::Analysis analysis;
    return server.stub().Analyze(&context, request, &analysis);
  };
  std::vector<v1::MeshChunk> chunks;
  EXPECT_STATUS(server.Mesh("sessions/sphere", &chunks), grpc::StatusCode::RESOURCE_EXHAUSTED,
                "a GetMesh of sessions/sphere needs");
  EXPECT_STATUS(analyze(), grpc::StatusCode::RESOURCE_EXHAUSTED,
                "an Analyze of sessions/sphere needs");
  other->Release();
  chunks.clear();
  ASSERT_TRUE(server.Mesh("sessions/sphere", &chunks).ok());
  EXPECT_EQ(chunks[0].reference().initial_vertex_count(), created.stats().disk_count());
  EXPECT_TRUE(analyze().ok());
  EXPECT_EQ(server.service().memory_in_use(), held);
}

TEST(SurfaceSessionTest, PerVertexSizingCreatesAVerifiedVariablePackingThatTunes) {
  TestServer server;
  const RawMesh sphere = IcosphereMesh(1, 3);
  v1::Session created;
  ASSERT_TRUE(server.Create(VariableRequest(sphere, 0.06, 1, "var"), &created).ok());
  ExpectVerified(created.stats());
  EXPECT_TRUE(created.sizing().has_per_vertex());
  v1::Session got;
  ASSERT_TRUE(server.Get("sessions/var", &got).ok());
  ExpectVerified(got.stats());
  EXPECT_EQ(got.sizing().per_vertex().radii_size(), static_cast<int>(sphere.vertices.size()));
  // The points carry their own radii, between the sizing's extremes, conflict-free by
  // min(r_i, r_j), and the density is theirs.
  std::vector<v1::PointsChunk> chunks;
  ASSERT_TRUE(server.Points("sessions/var", &chunks).ok());
  std::vector<Point3> points;
  std::vector<double> radii;
  for (const v1::PointsChunk& chunk : chunks) {
    for (int i = 0; i < chunk.z_size(); ++i) {
      points.push_back({chunk.xyr(3 * i), chunk.xyr(3 * i + 1), chunk.z(i)});
      radii.push_back(chunk.xyr(3 * i + 2));
    }
  }
  ASSERT_EQ(static_cast<int64_t>(points.size()), created.stats().disk_count());
  double square_sum = 0;
  std::set<double> distinct;
  for (size_t i = 0; i < points.size(); ++i) {
    EXPECT_GE(radii[i], 0.06);
    EXPECT_LE(radii[i], 0.12);
    distinct.insert(radii[i]);
    square_sum += radii[i] * radii[i];
    for (size_t j = i + 1; j < points.size(); ++j) {
      EXPECT_GE(Distance(points[i], points[j]), std::min(radii[i], radii[j]) * (1 - 1e-9));
    }
  }
  EXPECT_GT(distinct.size(), points.size() / 2);
  EXPECT_NEAR(created.stats().density(),
              std::numbers::pi * square_sum / 4 / MakeSurface(sphere).area(), 1e-12);
  // Its mesh is served.
  std::vector<v1::MeshChunk> mesh;
  ASSERT_TRUE(server.Mesh("sessions/var", &mesh).ok());
  EXPECT_GT(mesh[0].quality().triangle_count(), 0);
  // Tune: non-obtuse tuning of the variable packing, through the server; every revision verified,
  // the radii still the sizing's (between its extremes), fewer obtuse triangles, GetMesh agrees.
  const int64_t obtuse_before = mesh[0].quality().obtuse_count();
  ASSERT_GT(obtuse_before, 0);
  std::vector<v1::TuneProgress> progress;
  v1::TuneRequest non_obtuse;
  non_obtuse.set_name("sessions/var");
  non_obtuse.set_objective(v1::TUNE_OBJECTIVE_NON_OBTUSE);
  ASSERT_TRUE(server.Tune(non_obtuse, &progress).ok());
  ASSERT_FALSE(progress.empty());
  const v1::TuneProgress& last = progress.back();
  EXPECT_TRUE(last.done());
  for (const v1::TuneProgress& m : progress) {
    if (m.has_stats()) {
      EXPECT_TRUE(m.stats().conflict_free() && m.stats().maximal());
    }
  }
  EXPECT_GT(last.revision(), 1);
  EXPECT_EQ(last.non_obtuse().initial_quality().obtuse_count(), obtuse_before);
  EXPECT_LT(last.non_obtuse().quality().obtuse_count(), obtuse_before);
  EXPECT_EQ(last.stop_reason() == v1::STOP_REASON_NON_OBTUSE,
            last.non_obtuse().quality().obtuse_count() == 0)
      << last.stop_detail();
  v1::PackingStats stats;
  ASSERT_TRUE(server.Stats("sessions/var", &stats).ok());
  EXPECT_EQ(stats.revision(), last.revision());
  EXPECT_TRUE(stats.conflict_free() && stats.maximal());
  std::vector<v1::MeshChunk> tuned_mesh;
  ASSERT_TRUE(server.Mesh("sessions/var", &tuned_mesh).ok());
  EXPECT_EQ(tuned_mesh[0].vertex_count(), stats.disk_count());
  EXPECT_EQ(tuned_mesh[0].quality().obtuse_count(), last.non_obtuse().quality().obtuse_count());
  chunks.clear();
  ASSERT_TRUE(server.Points("sessions/var", &chunks).ok());
  int64_t served = 0;
  for (const v1::PointsChunk& chunk : chunks) {
    for (int i = 0; i < chunk.z_size(); ++i, ++served) {
      EXPECT_GE(chunk.xyr(3 * i + 2), 0.06 * (1 - 1e-12));
      EXPECT_LE(chunk.xyr(3 * i + 2), 0.12 * (1 + 1e-12));
    }
  }
  EXPECT_EQ(served, stats.disk_count());
  // And density tuning of it: towards 0.6, verified.
  progress.clear();
  ASSERT_TRUE(server.Tune(TuneRequestFor("sessions/var", 0.6), &progress).ok());
  ASSERT_FALSE(progress.empty());
  EXPECT_TRUE(progress.back().done());
  EXPECT_TRUE(progress.back().stats().conflict_free() && progress.back().stats().maximal());
  EXPECT_GT(progress.back().stats().density(), stats.density());
  // Same seed, same radii.
  v1::Session again;
  ASSERT_TRUE(server.Create(VariableRequest(sphere, 0.06, 1, "var2"), &again).ok());
  EXPECT_EQ(again.stats().disk_count(), created.stats().disk_count());
  EXPECT_EQ(again.stats().density(), created.stats().density());
}

TEST(SurfaceSessionTest, BadPerVertexSizingsAreRefusedWithThePlace) {
  TestServer server;
  v1::Session out;
  const RawMesh cube = CubeMesh();
  v1::CreateSessionRequest steep = VariableRequest(cube, 0.1, 1, "steep");
  steep.mutable_session()->mutable_sizing()->mutable_per_vertex()->set_radii(7, 1.5);
  EXPECT_STATUS(server.Create(steep, &out), grpc::StatusCode::INVALID_ARGUMENT,
                "session.sizing.per_vertex.radii: triangle ");
  EXPECT_STATUS(server.Create(steep, &out), grpc::StatusCode::INVALID_ARGUMENT, "1-Lipschitz");
  v1::CreateSessionRequest count = VariableRequest(cube, 0.1, 1, "count");
  count.mutable_session()->mutable_sizing()->mutable_per_vertex()->add_radii(0.1);
  EXPECT_STATUS(server.Create(count, &out), grpc::StatusCode::INVALID_ARGUMENT,
                "session.sizing.per_vertex.radii holds 9 radii; give one per mesh vertex (8)");
  v1::CreateSessionRequest nan = VariableRequest(cube, 0.1, 1, "nan");
  nan.mutable_session()->mutable_sizing()->mutable_per_vertex()->set_radii(2, std::nan(""));
  EXPECT_STATUS(server.Create(nan, &out), grpc::StatusCode::INVALID_ARGUMENT,
                "session.sizing.per_vertex.radii: the radius of vertex 2 is nan");
  v1::CreateSessionRequest zero = VariableRequest(cube, 0.1, 1, "zero");
  zero.mutable_session()->mutable_sizing()->mutable_per_vertex()->set_radii(0, 0);
  EXPECT_STATUS(server.Create(zero, &out), grpc::StatusCode::INVALID_ARGUMENT,
                "the radius of vertex 0 is 0");
  // Planar domains refuse per_vertex with the field path.
  v1::CreateSessionRequest planar = TorusRequest(1, 0.05, "planar");
  planar.mutable_session()->mutable_sizing()->mutable_per_vertex()->add_radii(0.05);
  EXPECT_STATUS(server.Create(planar, &out), grpc::StatusCode::INVALID_ARGUMENT,
                "session.sizing.per_vertex needs a surface domain");
  v1::ListSessionsResponse list;
  ASSERT_TRUE(server.List(0, "", &list).ok());
  EXPECT_EQ(list.sessions_size(), 0);
}

TEST(SurfaceSessionTest, BadMeshesAreRefusedWithThePlaceAndNothingIsStored) {
  TestServer server;
  RawMesh fins;
  fins.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
  fins.triangles = {{0, 1, 2}, {0, 1, 3}, {1, 0, 4}};
  v1::Session out;
  EXPECT_STATUS(server.Create(SurfaceRequest(fins, 0.1, "fins"), &out),
                grpc::StatusCode::INVALID_ARGUMENT,
                "session.domain.surface_mesh: the edge (0, 1) is non-manifold");
  RawMesh flat = CubeMesh();
  flat.vertices[7] = flat.vertices[6];
  EXPECT_STATUS(server.Create(SurfaceRequest(flat, 0.1, "flat"), &out),
                grpc::StatusCode::INVALID_ARGUMENT, "is degenerate");
  RawMesh twice = CubeMesh();
  twice.triangles.push_back(twice.triangles[0]);
  EXPECT_STATUS(server.Create(SurfaceRequest(twice, 0.1, "twice"), &out),
                grpc::StatusCode::INVALID_ARGUMENT, "triangle 12 (0, 2, 3) repeats triangle 0");
  v1::CreateSessionRequest zero = SurfaceRequest(CubeMesh(), 0, "zero");
  EXPECT_STATUS(server.Create(zero, &out), grpc::StatusCode::INVALID_ARGUMENT,
                "session.sizing.uniform.radius must be > 0");
  v1::ListSessionsResponse list;
  ASSERT_TRUE(server.List(0, "", &list).ok());
  EXPECT_EQ(list.sessions_size(), 0);
  // The ids are free again.
  EXPECT_TRUE(server.Create(SurfaceRequest(CubeMesh(), 0.2, "fins"), &out).ok());
}

}  // namespace
}  // namespace disktune

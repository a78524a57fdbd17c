// The conversions at the service's edge, without a server: every proto field reaches the engine
// type (and back) unchanged, bad values are INVALID_ARGUMENT naming their field path.
#include "server/service/convert.h"

#include <cmath>
#include <limits>
#include <string>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace disktune {
namespace {

using ::testing::HasSubstr;

v1::Domain Torus(double side) {
  v1::Domain d;
  d.mutable_periodic_square()->set_side(side);
  return d;
}

TEST(ConvertTest, DomainsReachTheEngineUnchanged) {
  absl::StatusOr<Domain> torus = DomainFromProto(Torus(2.5), "session.domain");
  ASSERT_TRUE(torus.ok()) << torus.status();
  EXPECT_TRUE(torus->periodic());
  EXPECT_EQ(torus->side(), 2.5);
  EXPECT_DOUBLE_EQ(torus->area(), 6.25);

  v1::Domain square;
  square.mutable_polygon()->set_wkt("POLYGON ((0 0, 2 0, 2 1, 0 1), (0.5 0.25, 1 0.25, 1 0.75))");
  absl::StatusOr<Domain> polygon = DomainFromProto(square, "session.domain");
  ASSERT_TRUE(polygon.ok()) << polygon.status();
  EXPECT_FALSE(polygon->periodic());
  EXPECT_DOUBLE_EQ(polygon->area(), 2 - 0.5 * 0.5 * 0.5);
}

TEST(ConvertTest, BadDomainsNameTheirFieldPath) {
  for (const double side : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    const absl::Status s = DomainFromProto(Torus(side), "session.domain").status();
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << side;
    EXPECT_THAT(s.message(), HasSubstr("session.domain")) << s;
  }
  EXPECT_EQ(DomainFromProto(v1::Domain(), "session.domain").status().code(),
            absl::StatusCode::kInvalidArgument);
  v1::Domain bowtie;
  bowtie.mutable_polygon()->set_wkt("POLYGON ((0 0, 1 1, 1 0, 0 1))");
  const absl::Status s = DomainFromProto(bowtie, "session.domain").status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("session.domain"));
}

TEST(ConvertTest, SurfaceMeshesReachTheEngineUnchanged) {
  v1::SurfaceMesh proto;
  for (const double c : {0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 2.0}) {
    proto.add_vertex_coordinates(c);
  }
  for (const int i : {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3}) proto.add_triangle_indices(i);
  absl::StatusOr<SurfaceMesh> mesh = SurfaceMeshFromProto(proto, "session.domain.surface_mesh");
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->triangle_count(), 4);
  EXPECT_EQ(mesh->vertices()[3], (Point3{0, 0, 2}));
  EXPECT_EQ(mesh->triangles()[1], (MeshTriangle{0, 1, 3}));
  EXPECT_EQ(mesh->euler_characteristic(), 2);

  v1::Domain domain;
  *domain.mutable_surface_mesh() = proto;
  EXPECT_EQ(DomainFromProto(domain, "session.domain").status().code(),
            absl::StatusCode::kUnimplemented);
}

TEST(ConvertTest, BadSurfaceMeshesNameTheirFieldAndPlace) {
  v1::SurfaceMesh proto;
  for (const double c : {0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0}) proto.add_vertex_coordinates(c);
  for (const int i : {0, 1, 2}) proto.add_triangle_indices(i);
  absl::Status s = SurfaceMeshFromProto(proto, "m").status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("m.vertex_coordinates must hold x, y, z for each vertex"));
  proto.add_vertex_coordinates(std::numeric_limits<double>::infinity());
  s = SurfaceMeshFromProto(proto, "m").status();
  EXPECT_THAT(s.message(), HasSubstr("m: vertex 2 has the coordinate inf"));
  proto.set_vertex_coordinates(8, 0);
  proto.add_triangle_indices(2);
  proto.add_triangle_indices(1);
  proto.add_triangle_indices(0);
  s = SurfaceMeshFromProto(proto, "m").status();
  EXPECT_THAT(s.message(), HasSubstr("m: triangle 1 (2, 1, 0) repeats triangle 0 (0, 1, 2)"));
  // The caps from the sizes alone.
  v1::SurfaceMesh huge;
  huge.mutable_triangle_indices()->Resize(static_cast<int>(3 * kMaxSurfaceTriangles + 3), 0);
  s = SurfaceMeshFromProto(huge, "m").status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("m.triangle_indices holds 4000001 triangles; at most"));
}

TEST(ConvertTest, SizingsReachTheEngineUnchanged) {
  const Domain torus = *Domain::PeriodicSquare(1);
  v1::Sizing uniform;
  uniform.mutable_uniform()->set_radius(0.02);
  absl::StatusOr<SizingFunction> u = SizingFromProto(uniform, torus, "session.sizing");
  ASSERT_TRUE(u.ok()) << u.status();
  EXPECT_TRUE(u->uniform());

  v1::Sizing radial;
  v1::RadialSizing* r = radial.mutable_radial();
  r->set_center_x(0.5);
  r->set_center_y(0.5);
  r->set_r_center(0.004);
  r->set_slope(0.03);
  r->set_r_min(0.004);
  r->set_r_max(0.016);
  absl::StatusOr<SizingFunction> s = SizingFromProto(radial, torus, "session.sizing");
  ASSERT_TRUE(s.ok()) << s.status();
  absl::StatusOr<SizingFunction> bound = s->BindTo(torus);
  ASSERT_TRUE(bound.ok()) << bound.status();
  EXPECT_DOUBLE_EQ(bound->Radius({0.5, 0.5}), 0.004);
  EXPECT_DOUBLE_EQ(bound->Radius({0.5, 0.7}), 0.004 + 0.03 * 0.2);
  EXPECT_DOUBLE_EQ(bound->max_radius(), 0.016);

  v1::Sizing grid;
  v1::GridSizing* g = grid.mutable_grid();
  g->set_nx(2);
  g->set_ny(2);
  for (const double v : {0.01, 0.012, 0.014, 0.016}) g->add_values(v);
  absl::StatusOr<SizingFunction> gs = SizingFromProto(grid, torus, "session.sizing");
  ASSERT_TRUE(gs.ok()) << gs.status();
  // Node (1, 0) sits at (side / nx, 0) on the torus.
  absl::StatusOr<SizingFunction> gb = gs->BindTo(torus);
  ASSERT_TRUE(gb.ok()) << gb.status();
  EXPECT_DOUBLE_EQ(gb->Radius({0.5, 0}), 0.012);
}

TEST(ConvertTest, BadSizingsNameTheirFieldPath) {
  const Domain torus = *Domain::PeriodicSquare(1);
  v1::Sizing none;
  EXPECT_EQ(SizingFromProto(none, torus, "session.sizing").status().code(),
            absl::StatusCode::kInvalidArgument);
  v1::Sizing bad_radius;
  bad_radius.mutable_uniform()->set_radius(-1);
  const absl::Status s = SizingFromProto(bad_radius, torus, "session.sizing").status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("session.sizing"));
  v1::Sizing grid;
  grid.mutable_grid()->set_nx(3);
  grid.mutable_grid()->set_ny(3);
  grid.mutable_grid()->add_values(0.01);  // 9 wanted
  const absl::Status g = SizingFromProto(grid, torus, "session.sizing").status();
  EXPECT_EQ(g.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(g.message(), HasSubstr("session.sizing"));
}

TEST(ConvertTest, TuneRequestsBecomeTunerOptions) {
  v1::TuneRequest request;
  request.set_target_density(0.75);
  request.set_phase(v1::TUNE_PHASE_EJECT_NEIGHBOR_ATTRACTOR);
  request.set_max_attempts(100);
  request.set_max_changes(20);
  request.set_max_seconds(1.5);
  absl::StatusOr<TuningOptions> options = TuningOptionsFromProto(request);
  ASSERT_TRUE(options.ok()) << options.status();
  EXPECT_EQ(options->target_density, 0.75);
  ASSERT_TRUE(options->phase.has_value());
  EXPECT_EQ(*options->phase, TuningPhase::kEjectNeighborAttractor);
  EXPECT_EQ(options->max_attempts, 100);
  EXPECT_EQ(options->max_changes, 20);
  EXPECT_EQ(options->max_duration, std::chrono::milliseconds(1500));

  request.set_phase(v1::TUNE_PHASE_UNSPECIFIED);
  options = TuningOptionsFromProto(request);
  ASSERT_TRUE(options.ok());
  EXPECT_FALSE(options->phase.has_value());
}

TEST(ConvertTest, EveryPhaseRoundTrips) {
  for (const auto& phases : {kInjectionPhases, kEjectionPhases}) {
    for (const TuningPhase phase : phases) {
      const v1::TunePhase proto = PhaseToProto(phase);
      EXPECT_NE(proto, v1::TUNE_PHASE_UNSPECIFIED);
      absl::StatusOr<TuningPhase> back = PhaseFromProto(proto);
      ASSERT_TRUE(back.ok());
      EXPECT_EQ(*back, phase);
      // The CLI's names are the enum's: the engine's name, upper case, after the prefix.
      std::string upper = "TUNE_PHASE_";
      for (const char c : PhaseName(phase)) upper.push_back(static_cast<char>(std::toupper(c)));
      EXPECT_EQ(v1::TunePhase_Name(proto), upper);
    }
  }
  EXPECT_EQ(PhaseFromProto(static_cast<v1::TunePhase>(42)).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(ConvertTest, StopReasonsOfFinalMessagesAreSet) {
  EXPECT_EQ(StopReasonToProto(TuningStop::kTargetReached), v1::STOP_REASON_TARGET_REACHED);
  EXPECT_EQ(StopReasonToProto(TuningStop::kSaturated), v1::STOP_REASON_SATURATED);
  EXPECT_EQ(StopReasonToProto(TuningStop::kBudgetExhausted), v1::STOP_REASON_BUDGET_EXHAUSTED);
  // These end the call with a status instead.
  EXPECT_EQ(StopReasonToProto(TuningStop::kCancelled), v1::STOP_REASON_UNSPECIFIED);
  EXPECT_EQ(StopReasonToProto(TuningStop::kDeadlineExceeded), v1::STOP_REASON_UNSPECIFIED);
}

TEST(ConvertTest, StatsAndProgressCarryEveryField) {
  PackingStats stats;
  stats.disk_count = 123;
  stats.density = 0.61;
  stats.conflict_free = true;
  stats.maximal = true;
  stats.min_distance_ratio = 1.01;
  stats.max_gap_ratio = 0.99;
  v1::PackingStats out;
  StatsToProto(stats, 7, 0.25, &out);
  EXPECT_EQ(out.disk_count(), 123);
  EXPECT_EQ(out.density(), 0.61);
  EXPECT_TRUE(out.conflict_free());
  EXPECT_TRUE(out.maximal());
  EXPECT_EQ(out.min_distance_ratio(), 1.01);
  EXPECT_EQ(out.max_gap_ratio(), 0.99);
  EXPECT_EQ(out.revision(), 7);

  TuningProgress progress;
  progress.phase = TuningPhase::kInjectCrystalGrowth;
  progress.attempts = 10;
  progress.applied = 6;
  progress.injected = 4;
  progress.ejected = 1;
  progress.moved = 3;
  progress.disk_count = 99;
  progress.density = 0.8;
  v1::TuneProgress message;
  TuneProgressToProto(progress, 12, &message);
  EXPECT_EQ(message.phase(), v1::TUNE_PHASE_INJECT_CRYSTAL_GROWTH);
  EXPECT_EQ(message.attempts(), 10);
  EXPECT_EQ(message.applied(), 6);
  EXPECT_EQ(message.injected(), 4);
  EXPECT_EQ(message.ejected(), 1);
  EXPECT_EQ(message.moved(), 3);
  EXPECT_EQ(message.disk_count(), 99);
  EXPECT_EQ(message.density(), 0.8);
  EXPECT_EQ(message.revision(), 12);
  EXPECT_FALSE(message.done());
}

TEST(ConvertTest, ReferenceComparisonInPercentOfTheDiagonal) {
  ReferenceComparison comparison;
  comparison.initial_vertex_count = 200;
  comparison.vertex_count = 180;
  comparison.vertex_count_change_percent = -10;
  PointSetDistance d;
  d.diagonal = 2;
  d.hausdorff = 0.02;
  d.rms = 0.01;
  d.a_to_b = {0.02, 0.005};
  comparison.distance = d;
  v1::ReferenceComparison out;
  ReferenceComparisonToProto(comparison, &out);
  EXPECT_EQ(out.initial_vertex_count(), 200);
  EXPECT_EQ(out.vertex_count(), 180);
  EXPECT_EQ(out.vertex_count_change_percent(), -10);
  EXPECT_DOUBLE_EQ(out.hausdorff_percent(), 1);
  EXPECT_DOUBLE_EQ(out.rms_percent(), 0.5);
  EXPECT_DOUBLE_EQ(out.directed_hausdorff_percent(), 1);
  EXPECT_DOUBLE_EQ(out.directed_rms_percent(), 0.25);
}

}  // namespace
}  // namespace disktune

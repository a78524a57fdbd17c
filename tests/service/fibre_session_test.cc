// Fibre sessions through the service: create with a fibre radius and gap, Vf in the stats, a
// Tune to a target Vf (converted exactly, refused with the reachable range), and the fibre
// descriptors of Analyze.
#include <cmath>
#include <numbers>

#include "tests/service/test_server.h"

namespace disktune {
namespace {

using ::testing::HasSubstr;

constexpr double kR = 0.0125;

v1::CreateSessionRequest FibreRequest(double gap, const std::string& id, uint64_t seed = 3) {
  v1::CreateSessionRequest request;
  request.set_session_id(id);
  request.mutable_session()->mutable_domain()->mutable_periodic_square()->set_side(1.0);
  request.mutable_session()->mutable_fibre()->set_fibre_radius(kR);
  request.mutable_session()->mutable_fibre()->set_min_gap(gap);
  request.mutable_session()->set_seed(seed);
  return request;
}

v1::TuneRequest VfTune(const std::string& name, double vf) {
  v1::TuneRequest request;
  request.set_name(name);
  request.set_target_fibre_volume_fraction(vf);
  return request;
}

double Vf(int64_t disks) { return static_cast<double>(disks) * std::numbers::pi * kR * kR; }

TEST(FibreSessionTest, CreateSetsTheSizingAndReportsTheVolumeFraction) {
  TestServer server;
  v1::Session session;
  ASSERT_TRUE(server.Create(FibreRequest(0.05 * kR, "f"), &session).ok());
  EXPECT_DOUBLE_EQ(session.sizing().uniform().radius(), 2.05 * kR);
  EXPECT_DOUBLE_EQ(session.fibre().fibre_radius(), kR);
  EXPECT_TRUE(session.stats().conflict_free() && session.stats().maximal());
  EXPECT_NEAR(session.stats().fibre_volume_fraction(), Vf(session.stats().disk_count()), 1e-15);
  EXPECT_NEAR(session.stats().fibre_volume_fraction(),
              session.stats().density() * std::pow(2 / 2.05, 2), 1e-12);
  v1::PackingStats stats;
  ASSERT_TRUE(server.Stats("sessions/f", &stats).ok());
  EXPECT_EQ(stats.fibre_volume_fraction(), session.stats().fibre_volume_fraction());
  v1::Session got;
  ASSERT_TRUE(server.Get("sessions/f", &got).ok());
  EXPECT_EQ(got.stats().fibre_volume_fraction(), stats.fibre_volume_fraction());
  // Plain sessions report 0.
  ASSERT_TRUE(server.Create(TorusRequest(1.0, 0.03, "plain"), &session).ok());
  EXPECT_EQ(session.stats().fibre_volume_fraction(), 0);
}

TEST(FibreSessionTest, BadFibreRequestsAreInvalid) {
  TestServer server;
  v1::Session session;
  v1::CreateSessionRequest polygon = FibreRequest(0, "p");
  polygon.mutable_session()->mutable_domain()->mutable_polygon()->set_wkt(
      "POLYGON ((0 0, 1 0, 1 1, 0 1))");
  grpc::Status status = server.Create(polygon, &session);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("periodic_square"));
  v1::CreateSessionRequest other = FibreRequest(0, "o");
  other.mutable_session()->mutable_sizing()->mutable_uniform()->set_radius(0.03);
  status = server.Create(other, &session);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("2 fibre_radius + min_gap"));
  for (const auto& [r, g] :
       {std::pair{0.0, 0.0}, std::pair{kR, -1e-3}, std::pair{std::nan(""), 0.0}}) {
    v1::CreateSessionRequest bad = FibreRequest(g, "b");
    bad.mutable_session()->mutable_fibre()->set_fibre_radius(r);
    status = server.Create(bad, &session);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << r << " " << g;
    EXPECT_THAT(status.error_message(), HasSubstr("session.fibre."));
  }
  // The sizing may be given when it is the fibres' one.
  v1::CreateSessionRequest same = FibreRequest(0.001, "s");
  same.mutable_session()->mutable_sizing()->mutable_uniform()->set_radius(2 * kR + 0.001);
  EXPECT_TRUE(server.Create(same, &session).ok());
}

TEST(FibreSessionTest, TunesToTheVolumeFractionWithinOneFibre) {
  TestServer server;
  for (const double gap : {0.0, 0.05 * kR}) {
    v1::Session session;
    const std::string id = gap == 0 ? "touching" : "gapped";
    ASSERT_TRUE(server.Create(FibreRequest(gap, id), &session).ok());
    for (const double vf : {0.60, 0.67, 0.70}) {
      std::vector<v1::TuneProgress> messages;
      const grpc::Status status = server.Tune(VfTune("sessions/" + id, vf), &messages);
      ASSERT_TRUE(status.ok()) << status.error_message();
      const v1::TuneProgress& last = messages.back();
      EXPECT_EQ(last.stop_reason(), v1::STOP_REASON_TARGET_REACHED);
      EXPECT_TRUE(last.stats().conflict_free() && last.stats().maximal());
      EXPECT_LE(std::abs(last.stats().fibre_volume_fraction() - vf),
                std::numbers::pi * kR * kR * (1 + 1e-9))
          << id << " " << vf;
      EXPECT_EQ(last.fibre_volume_fraction(), last.stats().fibre_volume_fraction());
    }
  }
}

TEST(FibreSessionTest, UnreachableOrMisdirectedVolumeFractionsAreInvalid) {
  TestServer server;
  v1::Session session;
  ASSERT_TRUE(server.Create(FibreRequest(0.05 * kR, "g"), &session).ok());
  std::vector<v1::TuneProgress> messages;
  // With g = 0.05 R the densest maximal packing holds 0.9069 (2 / 2.05)^2 = 0.8632.
  grpc::Status status = server.Tune(VfTune("sessions/g", 0.88), &messages);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("0.863"));
  EXPECT_THAT(status.error_message(), HasSubstr("out of reach"));
  status = server.Tune(VfTune("sessions/g", std::nan("")), &messages);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  v1::TuneRequest both = VfTune("sessions/g", 0.6);
  both.set_target_density(0.6);
  status = server.Tune(both, &messages);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("not both"));
  ASSERT_TRUE(server.Create(TorusRequest(1.0, 0.03, "plain"), &session).ok());
  status = server.Tune(VfTune("sessions/plain", 0.6), &messages);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("fibre session"));
  // A refused Tune leaves the session free for the next one.
  messages.clear();
  EXPECT_TRUE(server.Tune(VfTune("sessions/g", 0.6), &messages).ok());
}

TEST(FibreSessionTest, AnalyzeReturnsTheFibreDescriptors) {
  TestServer server;
  v1::Session session;
  ASSERT_TRUE(server.Create(FibreRequest(0.05 * kR, "d"), &session).ok());
  std::vector<v1::TuneProgress> messages;
  ASSERT_TRUE(server.Tune(VfTune("sessions/d", 0.67), &messages).ok());
  grpc::ClientContext context;
  v1::AnalyzeRequest request;
  request.set_name("sessions/d");
  request.set_max_frequency(20);
  request.set_include_fibre_descriptors(true);
  v1::Analysis analysis;
  ASSERT_TRUE(server.stub().Analyze(&context, request, &analysis).ok());
  const v1::FibreDescriptors& d = analysis.fibre_descriptors();
  EXPECT_EQ(d.fibre_radius(), kR);
  EXPECT_EQ(d.fibre_count(), messages.back().stats().disk_count());
  EXPECT_NEAR(d.volume_fraction(), 0.67, std::numbers::pi * kR * kR * 1.000001);
  ASSERT_EQ(d.nearest_size(), 3);
  EXPECT_GE(d.nearest(0).min(), 2.05 * kR * (1 - 1e-9));
  EXPECT_EQ(d.ripley_k_size(), 100);
  EXPECT_GT(d.voronoi_area_cv(), 0);
  EXPECT_FALSE(d.local_volume_fraction().empty());
  EXPECT_TRUE(analysis.fibre_descriptors_unavailable_reason().empty());
  // A polygon session gets the reason instead.
  v1::CreateSessionRequest polygon;
  polygon.set_session_id("poly");
  polygon.mutable_session()->mutable_domain()->mutable_polygon()->set_wkt(
      "POLYGON ((0 0, 1 0, 1 1, 0 1))");
  polygon.mutable_session()->mutable_sizing()->mutable_uniform()->set_radius(0.05);
  ASSERT_TRUE(server.Create(polygon, &session).ok());
  grpc::ClientContext context2;
  request.set_name("sessions/poly");
  ASSERT_TRUE(server.stub().Analyze(&context2, request, &analysis).ok());
  EXPECT_THAT(analysis.fibre_descriptors_unavailable_reason(), HasSubstr("polygon"));
}

}  // namespace
}  // namespace disktune

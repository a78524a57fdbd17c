// Analyze's g(r) and spectrum image behind a real grpc::Server: MPS's exclusion zone and tail,
// the image's size, symmetry and agreement with the radial power, polygons, validation of the
// new fields, and calls stopped promptly by a deadline or a cancel.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <thread>

#include "gmock/gmock.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "tests/service/test_server.h"

namespace disktune {
namespace {

v1::AnalyzeRequest Request(const std::string& name, int max_frequency = 0) {
  v1::AnalyzeRequest request;
  request.set_name(name);
  request.set_max_frequency(max_frequency);
  return request;
}

grpc::Status Analyze(TestServer& server, const v1::AnalyzeRequest& request, v1::Analysis* out) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  return server.stub().Analyze(&context, request, out);
}

TEST(AnalyzeRdfTest, MpsIsZeroBelowTheConflictDistanceAndTendsToOne) {
  TestServer server;
  v1::Session session;
  constexpr double kR = 0.02;
  ASSERT_TRUE(server.Create(TorusRequest(1, kR, "mps"), &session).ok());
  const int64_t n = session.stats().disk_count();
  v1::Analysis analysis;
  const grpc::Status status = Analyze(server, Request("sessions/mps", 10), &analysis);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(analysis.rdf_distance_size(), 100);
  ASSERT_EQ(analysis.rdf_value_size(), 100);
  EXPECT_TRUE(analysis.rdf_unavailable_reason().empty());
  EXPECT_EQ(analysis.rdf_reference_count(), n);
  const double d_hex = std::sqrt(2 / (std::sqrt(3.0) * static_cast<double>(n)));
  EXPECT_DOUBLE_EQ(analysis.rdf_hex_spacing(), d_hex);
  EXPECT_DOUBLE_EQ(analysis.rdf_distance(0), 0.02);
  EXPECT_DOUBLE_EQ(analysis.rdf_distance(99), 3.98);
  // Conflict-free: centres at least r apart (the disks of the density are of radius r / 2), so
  // g = 0 below r / d_hex (about 0.78 for MPS).
  double tail = 0;
  int tail_bins = 0;
  for (int k = 0; k < 100; ++k) {
    if ((k + 1) * 0.04 < kR * (1 - 1e-9) / d_hex) {
      EXPECT_EQ(analysis.rdf_value(k), 0) << "bin " << k;
    }
    if (analysis.rdf_distance(k) >= 3) {
      tail += analysis.rdf_value(k);
      ++tail_bins;
    }
  }
  EXPECT_NEAR(tail / tail_bins, 1.0, 0.08);
  // No image unless asked for.
  EXPECT_EQ(analysis.spectrum_image_size(), 0);
  EXPECT_EQ(analysis.spectrum_image_side(), 0);
}

TEST(AnalyzeSpectrumImageTest, ImageIsSymmetricAndAveragesToTheRadialPower) {
  TestServer server;
  v1::Session session;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.02, "mps"), &session).ok());
  const int64_t n = session.stats().disk_count();
  v1::AnalyzeRequest request = Request("sessions/mps", 40);
  request.set_include_spectrum_image(true);
  v1::Analysis analysis;
  const grpc::Status status = Analyze(server, request, &analysis);
  ASSERT_TRUE(status.ok()) << status.error_message();
  constexpr int kM = 40, kSide = 2 * kM + 1;
  ASSERT_EQ(analysis.spectrum_image_side(), kSide);
  ASSERT_EQ(analysis.spectrum_image_size(), kSide * kSide);
  const auto at = [&](int a, int b) { return analysis.spectrum_image((b + kM) * kSide + a + kM); };
  EXPECT_FLOAT_EQ(at(0, 0), static_cast<float>(n));
  for (int b = -kM; b <= kM; ++b) {
    for (int a = -kM; a <= kM; ++a) EXPECT_EQ(at(-a, -b), at(a, b)) << a << ", " << b;
  }
  // Annulus k of the radial power is the mean over the image's half plane there.
  for (const int k : {3, 20, 35}) {
    double sum = 0;
    int count = 0;
    for (int b = 0; b <= kM; ++b) {
      for (int a = -kM; a <= kM; ++a) {
        if ((b == 0 && a <= 0) || std::lround(std::hypot(a, b)) != k) continue;
        sum += at(a, b);
        ++count;
      }
    }
    EXPECT_NEAR(sum / count, analysis.power(k - 1), 1e-5 * analysis.power(k - 1)) << "k " << k;
  }
}

TEST(AnalyzeRdfTest, PolygonGetsTheBorderEstimatorAndNoImage) {
  TestServer server;
  v1::Session session;
  v1::CreateSessionRequest create = WktRequest("POLYGON ((0 0, 1 0, 1 1, 0 1))", 0.02);
  create.set_session_id("square");
  ASSERT_TRUE(server.Create(create, &session).ok());
  v1::AnalyzeRequest request = Request("sessions/square");
  request.set_include_spectrum_image(true);
  request.set_rdf_bins(50);
  request.set_rdf_max_distance(3);
  v1::Analysis analysis;
  ASSERT_TRUE(Analyze(server, request, &analysis).ok());
  EXPECT_EQ(analysis.spectrum_image_size(), 0);
  EXPECT_EQ(analysis.spectrum_image_side(), 0);
  ASSERT_EQ(analysis.rdf_value_size(), 50);
  EXPECT_DOUBLE_EQ(analysis.rdf_distance(49), 2.97);
  EXPECT_GT(analysis.rdf_reference_count(), 0);
  EXPECT_LT(analysis.rdf_reference_count(), session.stats().disk_count());
  // A polygon too small for the default reach: g(r) is left out with the reason, not an error.
  v1::CreateSessionRequest small = WktRequest("POLYGON ((0 0, 0.2 0, 0.2 0.2, 0 0.2))", 0.04);
  small.set_session_id("small");
  ASSERT_TRUE(server.Create(small, &session).ok());
  ASSERT_TRUE(Analyze(server, Request("sessions/small"), &analysis).ok());
  EXPECT_EQ(analysis.rdf_value_size(), 0);
  EXPECT_THAT(analysis.rdf_unavailable_reason(), ::testing::HasSubstr("smaller max distance"));
  // Asked for explicitly, the same is an error.
  request = Request("sessions/small");
  request.set_rdf_max_distance(4);
  EXPECT_STATUS(Analyze(server, request, &analysis), grpc::StatusCode::FAILED_PRECONDITION,
                "smaller max distance");
}

TEST(AnalyzeRdfTest, BadFieldsAreRefused) {
  ServerOptions options = TestServer::DefaultOptions();
  options.max_message_bytes = 4 << 20;
  TestServer server(options);
  v1::Session session;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.02, "mps"), &session).ok());
  v1::Analysis analysis;
  v1::AnalyzeRequest request = Request("sessions/mps");
  request.set_rdf_bins(-1);
  EXPECT_STATUS(Analyze(server, request, &analysis), grpc::StatusCode::INVALID_ARGUMENT,
                "rdf_bins must be in [1, 100000]");
  request.set_rdf_bins(100001);
  EXPECT_STATUS(Analyze(server, request, &analysis), grpc::StatusCode::INVALID_ARGUMENT,
                "rdf_bins");
  request.set_rdf_bins(0);
  request.set_rdf_max_distance(std::numeric_limits<double>::quiet_NaN());
  EXPECT_STATUS(Analyze(server, request, &analysis), grpc::StatusCode::INVALID_ARGUMENT,
                "rdf_max_distance must be finite and > 0");
  request.set_rdf_max_distance(-2);
  EXPECT_STATUS(Analyze(server, request, &analysis), grpc::StatusCode::INVALID_ARGUMENT,
                "rdf_max_distance");
  // 1741 disks: half the side is about 19.4 d_hex.
  request.set_rdf_max_distance(25);
  EXPECT_STATUS(Analyze(server, request, &analysis), grpc::StatusCode::FAILED_PRECONDITION,
                "at most 19.");
  // 4 (2049)^2 bytes do not fit a 4 MiB message: refused before any work.
  request = Request("sessions/mps", 1024);
  request.set_include_spectrum_image(true);
  EXPECT_STATUS(Analyze(server, request, &analysis), grpc::StatusCode::RESOURCE_EXHAUSTED,
                "max_frequency <= 442");
}

// About 43,000 disks at m = 499: 2e10 multiply-adds, many seconds of work.
constexpr double kBigRadius = 0.004;
constexpr int kBigFrequency = 499;

TEST(AnalyzeStopTest, DeadlineStopsThePeriodogramPromptly) {
  TestServer server;
  v1::Session session;
  ASSERT_TRUE(server.Create(TorusRequest(1, kBigRadius, "big"), &session).ok());
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(300));
  v1::Analysis analysis;
  const grpc::Status status =
      server.stub().Analyze(&context, Request("sessions/big", kBigFrequency), &analysis);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  // The handler itself stopped: shutting down waits for it.
  EXPECT_LT(server.ShutdownSeconds(), 2.0);
}

TEST(AnalyzeStopTest, CancelStopsThePeriodogramPromptly) {
  TestServer server;
  v1::Session session;
  ASSERT_TRUE(server.Create(TorusRequest(1, kBigRadius, "big"), &session).ok());
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(120));
  v1::Analysis analysis;
  grpc::Status status;
  std::thread call([&] {
    status = server.stub().Analyze(&context, Request("sessions/big", kBigFrequency), &analysis);
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto cancelled_at = std::chrono::steady_clock::now();
  context.TryCancel();
  call.join();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_LT(server.ShutdownSeconds(), 2.0);
  EXPECT_LT(std::chrono::steady_clock::now() - cancelled_at, std::chrono::seconds(3));
}

}  // namespace
}  // namespace disktune

// The engine's peak-memory estimates (server/engine/peak_memory.h) against the peaks measured
// through the service: the growth of this process's peak RSS (VmHWM, reset before each call) over
// a CreateSession, a GetMesh, an Analyze and a Tune, on uniform, variable-radius, polygon and
// boundary-conforming sessions. Every estimate must cover its measured peak and, when calibrating,
// not exceed it so much that the budget would refuse work it could do. DISKTUNE_PEAK_DISKS=N
// (default 1e5) sets the size; the README's figures are from 10^6 and 5 x 10^6, each run alone.
#include "server/engine/sampling/peak_memory.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "absl/status/statusor.h"
#include "server/engine/sampling/boundary_sampling.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"
#include "server/service/convert.h"
#include "tests/service/process_memory.h"
#include "tests/service/test_server.h"

namespace disktune {
namespace {

// An estimate may be this many times the measured peak (plus a few MB) before it is wasteful.
constexpr double kMaxOverestimate = 3.0;
// Below about this, heap pages that an earlier call freed and the next reuses hide allocations
// from the RSS (small analyses measure near 0).
constexpr double kSlackBytes = 16e6;

// Calibrating (DISKTUNE_PEAK_DISKS set, the test run alone): the estimates must also be close.
// Within the whole suite the heap holds pages earlier tests freed, which hide part of each
// call's allocations, so only the bound that matters for safety is checked.
bool Calibrating() { return std::getenv("DISKTUNE_PEAK_DISKS") != nullptr; }

double DisksFromEnvironment() {
  const char* text = std::getenv("DISKTUNE_PEAK_DISKS");
  const double n = text == nullptr ? 0 : std::atof(text);
  return n > 0 ? n : 1e5;
}

struct Case {
  std::string name;
  v1::CreateSessionRequest request;
  double target_density;
};

// The radius that gives about `disks` disks of an MPS on an area of `area`.
double RadiusFor(double disks, double area) { return std::sqrt(0.547 * 4 / M_PI * area / disks); }

Case Uniform(double disks) { return {"torus uniform", TorusRequest(1, RadiusFor(disks, 1)), 0.7}; }

Case Radial(double disks) {
  // r from r0 at the centre to 2 r0 at the corners: about 0.55 of the uniform count at r0.
  const double r0 = RadiusFor(disks * 0.55, 1);
  v1::CreateSessionRequest request = TorusRequest(1, 1);
  v1::RadialSizing* radial = request.mutable_session()->mutable_sizing()->mutable_radial();
  radial->set_center_x(0.5);
  radial->set_center_y(0.5);
  radial->set_r_center(r0);
  radial->set_slope(r0 / 0.71);
  radial->set_r_min(r0);
  radial->set_r_max(2 * r0);
  return {"torus radial", request, 0.6};
}

// A tiny smallest radius and few disks: the sampler's grid (about 4 cells a disk of the size
// asked for), not the packing, makes the create's peak.
Case WideRadial(double disks) {
  const double r_min = std::sqrt(2 / (4 * disks));
  v1::CreateSessionRequest request = TorusRequest(1, 1);
  v1::RadialSizing* radial = request.mutable_session()->mutable_sizing()->mutable_radial();
  radial->set_center_x(0.5);
  radial->set_center_y(0.5);
  radial->set_r_center(r_min);
  radial->set_slope(1);
  radial->set_r_min(r_min);
  radial->set_r_max(0.05);
  return {"torus wide", request, 0.6};
}

constexpr char kLWithHolesWkt[] =
    "POLYGON ((0 0, 1 0, 1 0.4, 0.4 0.4, 0.4 1, 0 1, 0 0), "
    "(0.1 0.1, 0.1 0.3, 0.3 0.3, 0.3 0.1, 0.1 0.1))";

Case Polygon(double disks, bool conforming) {
  // Area 0.64 - 0.04.
  v1::CreateSessionRequest request = WktRequest(kLWithHolesWkt, RadiusFor(disks, 0.6));
  request.mutable_session()->set_boundary_conforming(conforming);
  return {conforming ? "L conforming" : "L polygon", request, 0.7};
}

struct Peaks {
  double create = 0, mesh = 0, analyze = 0, tune = 0;
};

// `tight`: the estimate must not exceed the measure by much either. Not for analyses (a few MB
// that reused heap pages can hide) nor tunes (a time budget may stop them short of the target
// the estimate assumes).
void Report(const std::string& name, const char* what, double disks, double measured,
            double estimate, bool tight) {
  std::printf(
      "%-14s %-8s %9.0f disks: measured %8.1f MB (%6.1f B/disk), estimate %8.1f MB, x%.2f\n",
      name.c_str(), what, disks, measured / 1e6, measured / disks, estimate / 1e6,
      estimate / std::max(measured, 1.0));
  EXPECT_GE(estimate, measured) << name << " " << what;
  if (tight && Calibrating()) {
    EXPECT_LE(estimate, kMaxOverestimate * measured + kSlackBytes) << name << " " << what;
  }
}

TEST(PeakMemoryTest, EstimatesCoverMeasuredPeaks) {
  if (!ResetPeakRss()) GTEST_SKIP() << "/proc/self/clear_refs is not writable here";
  const double disks = DisksFromEnvironment();
  ServerOptions options = TestServer::DefaultOptions();
  options.max_disks_per_session = 6'000'000;
  TestServer server(options);
  for (const Case& c : {Uniform(disks), Radial(disks), WideRadial(disks), Polygon(disks, false),
                        Polygon(disks, true)}) {
    SCOPED_TRACE(c.name);
    const v1::Session& spec = c.request.session();
    absl::StatusOr<Domain> domain = DomainFromProto(spec.domain(), "domain");
    ASSERT_TRUE(domain.ok()) << domain.status();
    absl::StatusOr<SizingFunction> sizing = SizingFromProto(spec.sizing(), *domain, "sizing");
    ASSERT_TRUE(sizing.ok()) << sizing.status();
    absl::StatusOr<SizingFunction> bound = sizing->BindTo(*domain);
    ASSERT_TRUE(bound.ok()) << bound.status();

    v1::Session session;
    grpc::Status status;
    const double create = static_cast<double>(PeakRssGrowth(
        [&] { status = server.Create(c.request, &session, std::chrono::seconds(300)); }));
    ASSERT_TRUE(status.ok()) << status.error_message();
    const double n = static_cast<double>(session.stats().disk_count());
    Report(c.name, "create", n, create,
           EstimateCreatePeakBytes(*domain, *bound, spec.boundary_conforming()), true);

    // The same packing as the server's (same seed), for the estimates that need one.
    absl::StatusOr<Packing> packing =
        spec.boundary_conforming() ? SampleBoundaryConformingPacking(*domain, *bound, spec.seed())
                                   : SampleMaximalPoissonDisks(*domain, *bound, spec.seed());
    ASSERT_TRUE(packing.ok()) << packing.status();
    ASSERT_EQ(packing->size(), session.stats().disk_count());

    const double mesh = static_cast<double>(PeakRssGrowth([&] {
      grpc::ClientContext context;
      v1::GetMeshRequest request;
      request.set_name(session.name());
      auto reader = server.stub().GetMesh(&context, request);
      v1::MeshChunk chunk;
      while (reader->Read(&chunk)) {
      }
      status = reader->Finish();
    }));
    ASSERT_TRUE(status.ok()) << status.error_message();
    Report(c.name, "mesh", n, mesh, EstimateMeshPeakBytes(*packing), true);

    // A small frequency keeps the periodogram's time short; its memory is 8 (2m + 1)^2 bytes.
    constexpr int kFrequency = 48;
    const bool periodic = domain->periodic();
    const double analyze = static_cast<double>(PeakRssGrowth([&] {
      grpc::ClientContext context;
      v1::AnalyzeRequest request;
      request.set_name(session.name());
      request.set_max_frequency(kFrequency);
      request.set_include_spectrum_image(periodic);
      v1::Analysis analysis;
      status = server.stub().Analyze(&context, request, &analysis);
    }));
    ASSERT_TRUE(status.ok()) << status.error_message();
    Report(c.name, "analyze", n, analyze,
           EstimateAnalysisPeakBytes(*packing, periodic ? kFrequency : 0, periodic), false);

    std::vector<v1::TuneProgress> messages;
    v1::TuneRequest tune = TuneRequestFor(session.name(), c.target_density);
    tune.set_max_seconds(3);
    const double tuned = static_cast<double>(
        PeakRssGrowth([&] { status = server.Tune(tune, &messages, std::chrono::seconds(300)); }));
    ASSERT_TRUE(status.ok()) << status.error_message();
    Report(c.name, "tune", n, tuned, EstimateTunePeakBytes(*packing, c.target_density), false);
    ASSERT_TRUE(server.Delete(session.name()).ok());
  }
}

}  // namespace
}  // namespace disktune

// libFuzzer target: the conversion of requests, what CreateSession and Tune do with untrusted
// input before any work. The first byte picks the message, the rest is its wire form:
//   0: a v1::Session -> DomainFromProto, SizingFromProto, BindTo, and the estimates the service
//      checks its caps against (disks, grid cells, boundary work, peak memory); on a surface
//      domain SurfaceMeshFromProto and SurfaceSizingFromProto (uniform or per_vertex);
//   1: a v1::TuneRequest -> TuningOptionsFromProto.
// Every failure must be a status; what is accepted must be usable (positive finite radii).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "disktune/v1/packing.pb.h"
#include "disktune/v1/packing_service.pb.h"
#include "google/protobuf/stubs/logging.h"
#include "server/engine/sampling/boundary_sampling.h"
#include "server/engine/sampling/maximal_poisson_disk_sampling.h"
#include "server/engine/sampling/peak_memory.h"
#include "server/service/convert.h"

namespace {

// A surface domain: its mesh, then its sizing (uniform or per_vertex); what is accepted has a
// positive finite radius, and a per-vertex sizing's extremes are ordered with it.
void CheckSurfaceSession(const disktune::v1::Session& session) {
  absl::StatusOr<disktune::SurfaceMesh> mesh =
      disktune::SurfaceMeshFromProto(session.domain().surface_mesh(), "session.domain");
  if (!mesh.ok()) return;
  absl::StatusOr<disktune::SurfaceSessionSizing> sizing =
      disktune::SurfaceSizingFromProto(session.sizing(), *mesh, "session.sizing");
  if (!sizing.ok()) return;
  if (!(sizing->radius > 0) || !std::isfinite(sizing->radius)) __builtin_trap();
  if (sizing->per_vertex.has_value() && (sizing->per_vertex->min_radius() != sizing->radius ||
                                         !(sizing->per_vertex->max_radius() >= sizing->radius) ||
                                         !std::isfinite(sizing->per_vertex->max_radius()))) {
    __builtin_trap();
  }
}

void CheckSession(const disktune::v1::Session& session) {
  if (session.domain().has_surface_mesh()) {
    CheckSurfaceSession(session);
    return;
  }
  absl::StatusOr<disktune::Domain> domain =
      disktune::DomainFromProto(session.domain(), "session.domain");
  if (!domain.ok()) return;
  if (!(domain->area() > 0) || !std::isfinite(domain->area())) __builtin_trap();
  absl::StatusOr<disktune::SizingFunction> sizing =
      disktune::SizingFromProto(session.sizing(), *domain, "session.sizing");
  if (!sizing.ok()) return;
  absl::StatusOr<disktune::SizingFunction> bound = sizing->BindTo(*domain);
  if (!bound.ok()) return;
  if (!(bound->min_radius() > 0) || !(bound->min_radius() <= bound->max_radius()) ||
      !std::isfinite(bound->max_radius())) {
    __builtin_trap();
  }
  // NaN is allowed (the service compares with !(x <= cap)); negative is not.
  const double estimates[] = {
      disktune::EstimateMpsDiskCount(*domain, *bound),
      disktune::EstimateMpsGridCells(*domain, *bound),
      disktune::EstimateMpsBoundaryWork(*domain, *bound),
      disktune::EstimateCreatePeakBytes(*domain, *bound, session.boundary_conforming()),
      domain->periodic() ? 0.0 : disktune::EstimateBoundaryDiskCount(*domain, *bound),
      domain->periodic() ? 0.0 : disktune::EstimateBoundarySamplingWork(*domain, *bound),
  };
  for (const double e : estimates) {
    if (e < 0) __builtin_trap();
  }
}

void Quiet(google::protobuf::LogLevel, const char*, int, const std::string&) {}

}  // namespace

// Protobuf logs every string field with invalid UTF-8 it parses; at thousands of inputs a second
// that logging, not the conversion, would be what is measured.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  google::protobuf::SetLogHandler(&Quiet);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const int kind = data[0] % 2;
  ++data;
  --size;
  if (kind == 0) {
    disktune::v1::Session session;
    if (session.ParseFromArray(data, static_cast<int>(size))) CheckSession(session);
  } else {
    disktune::v1::TuneRequest request;
    if (request.ParseFromArray(data, static_cast<int>(size))) {
      absl::StatusOr<disktune::TuningOptions> options = disktune::TuningOptionsFromProto(request);
      if (options.ok() && !std::isfinite(options->target_density)) __builtin_trap();
    }
  }
  return 0;
}

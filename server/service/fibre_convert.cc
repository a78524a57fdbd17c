#include "server/service/fibre_convert.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "google/protobuf/io/coded_stream.h"
#include "google/protobuf/wire_format_lite.h"
#include "server/service/convert.h"

namespace disktune {

absl::StatusOr<v1::Sizing> CreateSizing(const v1::Session& session) {
  if (!session.has_fibre()) return session.sizing();
  const FibreParameters fibres{session.fibre().fibre_radius(), session.fibre().min_gap()};
  if (absl::Status s = ValidateFibreParameters(fibres); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("session.fibre.", s.message()));
  }
  if (!session.domain().has_periodic_square()) {
    return absl::InvalidArgumentError(
        "session.fibre needs a periodic_square domain (a periodic RVE); unset it for polygon "
        "sessions");
  }
  const double r = fibres.sampling_radius();
  if (session.sizing().kind_case() == v1::Sizing::KIND_NOT_SET) {
    v1::Sizing sizing;
    sizing.mutable_uniform()->set_radius(r);
    return sizing;
  }
  if (!session.sizing().has_uniform() ||
      !(std::abs(session.sizing().uniform().radius() - r) <= 1e-12 * r)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "session.sizing of a fibre session must be unset or uniform with radius 2 fibre_radius + "
        "min_gap = %.17g (the fibres' conflict and coverage radius)",
        r));
  }
  return session.sizing();
}

bool SpecHasFibre(const std::string& spec_bytes) {
  using google::protobuf::internal::WireFormatLite;
  google::protobuf::io::CodedInputStream in(reinterpret_cast<const uint8_t*>(spec_bytes.data()),
                                            static_cast<int>(spec_bytes.size()));
  for (uint32_t tag = in.ReadTag(); tag != 0; tag = in.ReadTag()) {
    if (WireFormatLite::GetTagFieldNumber(tag) == v1::Session::kFibreFieldNumber) return true;
    if (!WireFormatLite::SkipField(&in, tag)) return false;
  }
  return false;
}

std::optional<FibreParameters> FibreOf(const v1::Session& spec) {
  if (!spec.has_fibre()) return std::nullopt;
  return FibreParameters{spec.fibre().fibre_radius(), spec.fibre().min_gap()};
}

double FibreVolumeFractionOf(const v1::Session& spec, int64_t disk_count) {
  const std::optional<FibreParameters> fibres = FibreOf(spec);
  if (!fibres.has_value()) return 0;
  const double side = spec.domain().periodic_square().side();
  return FibreVolumeFraction(*fibres, disk_count, side * side);
}

absl::Status ApplyFibreTarget(const v1::TuneRequest& request, const v1::Session& spec,
                              TuningOptions* options) {
  const double vf = request.target_fibre_volume_fraction();
  if (vf == 0) return absl::OkStatus();
  if (request.target_density() != 0) {
    return absl::InvalidArgumentError(
        "give one of target_density and target_fibre_volume_fraction, not both");
  }
  const std::optional<FibreParameters> fibres = FibreOf(spec);
  if (!fibres.has_value()) {
    return absl::InvalidArgumentError(
        absl::StrCat("target_fibre_volume_fraction needs a fibre session (Session.fibre); ",
                     request.name(), " is not one: give target_density instead"));
  }
  const double lo = SparsestVolumeFraction(*fibres), hi = DensestVolumeFraction(*fibres);
  // Negated so that NaN fails too.
  if (!(vf >= lo && vf <= hi)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "target_fibre_volume_fraction %.17g is out of reach for fibres of radius %.17g with a gap "
        "of %.17g: maximal packings hold Vf in [%.6f, %.6f] (the lattice densities [%.6f, %.6f] "
        "times (2 R / r)^2 = %.6f)",
        vf, fibres->fibre_radius, fibres->min_gap, lo, hi, kSparsestDensity, kDensestDensity,
        fibres->volume_fraction_per_density()));
  }
  // Rounding may put the converted limits a hair outside the tuner's range.
  options->target_density =
      std::clamp(DensityForVolumeFraction(*fibres, vf), kSparsestDensity, kDensestDensity);
  return absl::OkStatus();
}

absl::StatusOr<FibreDescriptorOptions> FibreDescriptorOptionsFor(const v1::Session& spec,
                                                                 const Packing& packing) {
  if (!packing.domain().periodic()) {
    return absl::FailedPreconditionError(
        "the fibre descriptors use periodic distances: this session's domain is a polygon");
  }
  if (!packing.sizing().uniform()) {
    return absl::FailedPreconditionError(
        "the fibre descriptors need fibres of one radius: this session's sizing varies");
  }
  FibreDescriptorOptions options;
  const std::optional<FibreParameters> fibres = FibreOf(spec);
  options.fibre_radius = fibres.has_value() ? fibres->fibre_radius : packing.max_radius() / 2;
  return options;
}

void FibreDescriptorsToProto(const FibreDescriptors& d, v1::FibreDescriptors* out) {
  out->set_fibre_radius(d.fibre_radius);
  out->set_fibre_count(d.fibre_count);
  out->set_volume_fraction(d.volume_fraction);
  for (const NeighbourDistances& n : d.nearest) {
    v1::NeighbourDistances* p = out->add_nearest();
    p->set_k(n.k);
    p->set_mean(n.mean);
    p->set_sd(n.sd);
    p->set_min(n.min);
    p->set_max(n.max);
    HistogramToProto(n.histogram, p->mutable_histogram());
  }
  out->mutable_ripley_distance()->Add(d.ripley_distance.begin(), d.ripley_distance.end());
  out->mutable_ripley_k()->Add(d.ripley_k.begin(), d.ripley_k.end());
  out->mutable_ripley_l_minus_r()->Add(d.ripley_l_minus_r.begin(), d.ripley_l_minus_r.end());
  HistogramToProto(d.orientation, out->mutable_orientation());
  out->set_orientation_order(d.orientation_order);
  out->set_orientation_chi_square(d.orientation_chi_square);
  out->set_voronoi_mean_area(d.voronoi_mean_area);
  out->set_voronoi_area_cv(d.voronoi_area_cv);
  HistogramToProto(d.voronoi_area, out->mutable_voronoi_area());
  for (const LocalVolumeFraction& w : d.local_volume_fraction) {
    v1::LocalVolumeFraction* p = out->add_local_volume_fraction();
    p->set_window_diameters(w.window_diameters);
    p->set_window_side(w.window_side);
    p->set_window_count(w.window_count);
    p->set_mean(w.mean);
    p->set_sd(w.sd);
    p->set_min(w.min);
    p->set_max(w.max);
  }
}

}  // namespace disktune

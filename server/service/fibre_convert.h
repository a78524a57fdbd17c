// Proto <-> engine for fibre sessions (issue 14, guide section 10): the fibre parameters of a
// create, the fibre volume fraction of stats and progress, a Tune's Vf target converted to its
// density, and the fibre descriptors of Analyze. The session's stored spec carries the fibre
// parameters, so every reader derives them from it.
#ifndef DISKTUNE_SERVER_SERVICE_FIBRE_CONVERT_H_
#define DISKTUNE_SERVER_SERVICE_FIBRE_CONVERT_H_

#include <cstdint>
#include <optional>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "disktune/v1/packing.pb.h"
#include "disktune/v1/packing_service.pb.h"
#include "server/engine/analysis/fibre_descriptors.h"
#include "server/engine/packing/packing.h"
#include "server/engine/tuning/density_tuner.h"
#include "server/engine/tuning/fibre_parameters.h"

namespace disktune {

// The sizing a create samples with: session.sizing, or for a fibre session uniform r = 2 R + g
// when the sizing is unset. INVALID_ARGUMENT for fibre parameters out of range, a fibre session
// on a polygon, or a fibre session's sizing that is not uniform r (relative 1e-12).
absl::StatusOr<v1::Sizing> CreateSizing(const v1::Session& session);

// Whether a stored session's serialized spec has fibre parameters, found without decoding the
// rest (a polygon's WKT may be 16 MiB).
bool SpecHasFibre(const std::string& spec_bytes);

// The stored session's fibre parameters, or nullopt for other sessions.
std::optional<FibreParameters> FibreOf(const v1::Session& spec);

// N pi R^2 / area for a fibre session of `disk_count` disks, else 0.
double FibreVolumeFractionOf(const v1::Session& spec, int64_t disk_count);

// Sets options->target_density from request.target_fibre_volume_fraction when that is set.
// INVALID_ARGUMENT when both targets are set, when the session is not a fibre session, or when
// the Vf lies outside what maximal packings with this gap hold (the message gives the range).
absl::Status ApplyFibreTarget(const v1::TuneRequest& request, const v1::Session& spec,
                              TuningOptions* options);

// The descriptor options for `packing` of session `spec`: the fibre radius R of a fibre session,
// else r / 2. FAILED_PRECONDITION for polygons and variable radii (the reason Analyze reports).
absl::StatusOr<FibreDescriptorOptions> FibreDescriptorOptionsFor(const v1::Session& spec,
                                                                 const Packing& packing);

void FibreDescriptorsToProto(const FibreDescriptors& descriptors, v1::FibreDescriptors* out);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_FIBRE_CONVERT_H_

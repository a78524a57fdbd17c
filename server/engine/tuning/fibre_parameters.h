// Fibre packings (guide section 10): fibres of radius R with a minimum gap g >= 0 between them are
// the disks of radius R at the centres of a packing whose conflict and coverage radius is
// r = 2 R + g. The packing's conflict rule (centres at least r apart) keeps the fibres g apart,
// so every state the tuner passes through is a valid fibre arrangement, and its fibre volume
// fraction is Vf = N pi R^2 / A = density (2 R / r)^2: one disk's density, pi r^2 / (4 A), is one
// fibre's Vf, pi R^2 / A.
#ifndef DISKTUNE_SERVER_ENGINE_TUNING_FIBRE_PARAMETERS_H_
#define DISKTUNE_SERVER_ENGINE_TUNING_FIBRE_PARAMETERS_H_

#include <cstdint>

#include "absl/status/status.h"

namespace disktune {

struct FibreParameters {
  double fibre_radius = 0;  // R
  double min_gap = 0;       // g
  // r = 2 R + g.
  double sampling_radius() const { return 2 * fibre_radius + min_gap; }
  // (2 R / r)^2, Vf over density.
  double volume_fraction_per_density() const {
    const double q = 2 * fibre_radius / sampling_radius();
    return q * q;
  }
};

// INVALID_ARGUMENT unless R is finite and in [kMinLength, kMaxLength / 4] and g is finite, >= 0
// and at most kMaxLength / 2 (so that r stays in the engine's range); the messages name
// `fibre_radius` and `min_gap`.
absl::Status ValidateFibreParameters(const FibreParameters& fibres);

// N pi R^2 / A.
double FibreVolumeFraction(const FibreParameters& fibres, int64_t fibre_count, double area);

// The density whose packing has fibre volume fraction `vf`: vf (r / 2 R)^2.
double DensityForVolumeFraction(const FibreParameters& fibres, double vf);

// The fibre volume fractions of the sparsest and densest maximal packings (the triangular
// lattices of sides sqrt(3) r and r): every maximal packing's Vf lies between them.
double SparsestVolumeFraction(const FibreParameters& fibres);
double DensestVolumeFraction(const FibreParameters& fibres);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_TUNING_FIBRE_PARAMETERS_H_

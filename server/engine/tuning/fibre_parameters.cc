#include "server/engine/tuning/fibre_parameters.h"

#include <cmath>
#include <numbers>

#include "absl/strings/str_cat.h"
#include "server/engine/geometry/geometry.h"
#include "server/engine/tuning/density_tuner.h"

namespace disktune {

absl::Status ValidateFibreParameters(const FibreParameters& fibres) {
  const double r = fibres.fibre_radius, g = fibres.min_gap;
  if (!(std::isfinite(r) && r >= kMinLength && r <= kMaxLength / 4)) {
    return absl::InvalidArgumentError(absl::StrCat("fibre_radius must be finite and in [",
                                                   kMinLength, ", ", kMaxLength / 4, "], got ", r));
  }
  if (!(std::isfinite(g) && g >= 0 && g <= kMaxLength / 2)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "min_gap must be finite and in [0, ", kMaxLength / 2, "] (0: fibres may touch), got ", g));
  }
  return absl::OkStatus();
}

double FibreVolumeFraction(const FibreParameters& fibres, int64_t fibre_count, double area) {
  return static_cast<double>(fibre_count) * std::numbers::pi * fibres.fibre_radius *
         fibres.fibre_radius / area;
}

double DensityForVolumeFraction(const FibreParameters& fibres, double vf) {
  const double q = fibres.sampling_radius() / (2 * fibres.fibre_radius);
  return vf * q * q;
}

double SparsestVolumeFraction(const FibreParameters& fibres) {
  return kSparsestDensity * fibres.volume_fraction_per_density();
}

double DensestVolumeFraction(const FibreParameters& fibres) {
  return kDensestDensity * fibres.volume_fraction_per_density();
}

}  // namespace disktune

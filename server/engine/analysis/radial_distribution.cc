#include "server/engine/analysis/radial_distribution.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "absl/strings/str_cat.h"
#include "server/engine/base/status_macros.h"

namespace disktune {

double HexagonalSpacing(double area, int64_t n) {
  return std::sqrt(2 * area / (std::sqrt(3.0) * static_cast<double>(n)));
}

absl::Status CheckRadialDistributionOptions(const RadialDistributionOptions& options) {
  if (options.bins < 1 || options.bins > 100000) {
    return absl::InvalidArgumentError(
        absl::StrCat("the radial distribution needs 1 to 100000 bins, got ", options.bins));
  }
  if (!std::isfinite(options.max_distance) || options.max_distance <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("the radial distribution's max distance must be finite and > 0 (in units "
                     "of the hexagonal spacing), got ",
                     options.max_distance));
  }
  return absl::OkStatus();
}

absl::StatusOr<RadialDistribution> ComputeRadialDistribution(
    const Packing& packing, const RadialDistributionOptions& options, const RunControl& control) {
  RETURN_IF_ERROR(CheckRadialDistributionOptions(options));
  const int64_t n = packing.size();
  if (n < 2) {
    return absl::FailedPreconditionError(
        absl::StrCat("the radial distribution needs at least 2 disks, the packing has ", n));
  }
  const Domain& domain = packing.domain();
  const double area = domain.area();
  const double d_hex = HexagonalSpacing(area, n);
  double max_distance = options.max_distance;
  if (domain.periodic() && options.shrink_to_fit) {
    max_distance = std::min(max_distance, domain.side() / 2 / d_hex);
  }
  const double reach = max_distance * d_hex;
  // (A hair of slack so that a shrunk reach passes despite rounding.)
  if (domain.periodic() && reach > domain.side() / 2 * (1 + kRoundOff)) {
    return absl::FailedPreconditionError(absl::StrCat(
        "the radial distribution up to ", options.max_distance, " d_hex = ", reach,
        " exceeds half the torus side (", domain.side() / 2, ") with ", n,
        " disks; ask for a max distance of at most ", domain.side() / 2 / d_hex, " d_hex"));
  }
  const int bins = options.bins;
  const double bin_width = reach / bins;
  std::vector<int64_t> counts(bins, 0);
  int64_t references = 0;
  constexpr int32_t kPollCenters = 512;
  for (int32_t i = 0; i < n; ++i) {
    if (i % kPollCenters == 0 && control.ShouldStop()) return control.StopStatus();
    const Point2 p = packing.center(i);
    if (!domain.periodic()) {
      // Reduced sample: the square around p holds the disk of radius `reach`, so when it lies in
      // D every annulus around p does.
      const Box2 box{{p.x - reach, p.y - reach}, {p.x + reach, p.y + reach}};
      if (domain.Classify(box) != BoxRelation::kInside) continue;
    }
    ++references;
    packing.ForEachWithin(p, reach, [&](int32_t j, Vector2 d) {
      if (j == i) return;
      const int k = static_cast<int>(Length(d) / bin_width);
      if (k < bins) ++counts[k];  // the distance equal to reach falls out
    });
  }
  if (references == 0) {
    return absl::FailedPreconditionError(absl::StrCat(
        "no disk lies ", max_distance, " d_hex (= ", reach,
        ") inside the domain, so the border estimator of the radial distribution has no "
        "reference disk; ask for a smaller max distance"));
  }
  RadialDistribution out;
  out.hex_spacing = d_hex;
  out.reference_count = references;
  out.distance.resize(bins);
  out.value.resize(bins);
  // Expected pairs per unit area around a reference centre for an ideal gas: (N - 1) / A.
  const double pair_density = static_cast<double>(references) * static_cast<double>(n - 1) / area;
  for (int k = 0; k < bins; ++k) {
    const double lo = k * bin_width, hi = (k + 1) * bin_width;
    out.distance[k] = (k + 0.5) * max_distance / bins;
    out.value[k] =
        static_cast<double>(counts[k]) / (pair_density * std::numbers::pi * (hi * hi - lo * lo));
  }
  return out;
}

}  // namespace disktune

#include "server/engine/sampling/fibre_references.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "absl/strings/str_cat.h"
#include "server/engine/base/random.h"
#include "server/engine/base/status_macros.h"
#include "server/engine/domain/domain.h"
#include "server/engine/domain/sizing_function.h"

namespace disktune {
namespace {

absl::Status CheckInputs(double side, double volume_fraction, int64_t fibre_count) {
  if (!(std::isfinite(side) && side > 0)) {
    return absl::InvalidArgumentError(absl::StrCat("the side must be finite and > 0, got ", side));
  }
  if (!(volume_fraction > 0 && volume_fraction < 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("the fibre volume fraction must be in (0, 1), got ", volume_fraction));
  }
  if (fibre_count < 4 || fibre_count > 100000000) {
    return absl::InvalidArgumentError(
        absl::StrCat("the fibre count must be in [4, 10^8], got ", fibre_count));
  }
  return absl::OkStatus();
}

// A packing of the torus whose sampling radius is the fibres' diameter, for the neighbour grid.
absl::StatusOr<Packing> EmptyPacking(double side, double sampling_radius) {
  ASSIGN_OR_RETURN(const Domain domain, Domain::PeriodicSquare(side));
  ASSIGN_OR_RETURN(const SizingFunction uniform, SizingFunction::Uniform(sampling_radius));
  ASSIGN_OR_RETURN(SizingFunction bound, uniform.BindTo(domain));
  return Packing(domain, std::move(bound));
}

// The lattice of the given rows with R for the exact Vf; fails when neighbours overlap.
absl::StatusOr<FibreReference> Lattice(double side, double volume_fraction, int64_t nx, int64_t ny,
                                       bool hexagonal) {
  const double count = static_cast<double>(nx * ny);
  const double r = std::sqrt(volume_fraction * side * side / (count * std::numbers::pi));
  const double ax = side / static_cast<double>(nx), ay = side / static_cast<double>(ny);
  const double spacing = hexagonal ? std::min(ax, std::hypot(ax / 2, ay)) : std::min(ax, ay);
  if (2 * r > spacing) {
    return absl::InvalidArgumentError(
        absl::StrCat(hexagonal ? "a hexagonal" : "a square", " lattice of ", nx, " x ", ny,
                     " fibres cannot hold Vf ", volume_fraction, ": the fibres would overlap"));
  }
  ASSIGN_OR_RETURN(Packing packing, EmptyPacking(side, 2 * r));
  packing.Reserve(static_cast<size_t>(nx * ny));
  for (int64_t j = 0; j < ny; ++j) {
    const double shift = hexagonal && j % 2 == 1 ? ax / 2 : 0;
    for (int64_t i = 0; i < nx; ++i) {
      packing.Add(
          {(static_cast<double>(i) + 0.5) * ax + shift, (static_cast<double>(j) + 0.5) * ay});
    }
  }
  return FibreReference{std::move(packing), r};
}

}  // namespace

absl::StatusOr<FibreReference> HexagonalFibreLattice(double side, double volume_fraction,
                                                     int64_t fibre_count) {
  RETURN_IF_ERROR(CheckInputs(side, volume_fraction, fibre_count));
  // Equilateral rows: n_y / n_x = 2 / sqrt(3), n_y even so that the shifted rows close up.
  const double n = static_cast<double>(fibre_count);
  const int64_t nx = std::max<int64_t>(2, std::llround(std::sqrt(n * std::sqrt(3.0) / 2)));
  const int64_t ny =
      std::max<int64_t>(2, 2 * std::llround(static_cast<double>(nx) / std::sqrt(3.0)));
  return Lattice(side, volume_fraction, nx, ny, /*hexagonal=*/true);
}

absl::StatusOr<FibreReference> SquareFibreLattice(double side, double volume_fraction,
                                                  int64_t fibre_count) {
  RETURN_IF_ERROR(CheckInputs(side, volume_fraction, fibre_count));
  const int64_t n = std::max<int64_t>(2, std::llround(std::sqrt(static_cast<double>(fibre_count))));
  return Lattice(side, volume_fraction, n, n, /*hexagonal=*/false);
}

absl::StatusOr<FibreReference> RandomSequentialAdsorption(double side, double fibre_radius,
                                                          double min_gap, double volume_fraction,
                                                          int64_t max_attempts, uint64_t seed,
                                                          const RunControl& control) {
  if (!(std::isfinite(fibre_radius) && fibre_radius > 0 && std::isfinite(min_gap) && min_gap >= 0 &&
        4 * (2 * fibre_radius + min_gap) < side)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "RSA needs R > 0 and g >= 0 with 2 R + g under a quarter of the side, got R = ",
        fibre_radius, ", g = ", min_gap));
  }
  if (!(volume_fraction > 0 && volume_fraction < 1) || max_attempts < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("RSA needs a volume fraction in (0, 1) and at least one attempt, got ",
                     volume_fraction, " and ", max_attempts));
  }
  ASSIGN_OR_RETURN(Packing packing, EmptyPacking(side, 2 * fibre_radius + min_gap));
  const double fibre_area = std::numbers::pi * fibre_radius * fibre_radius;
  const auto wanted = static_cast<int64_t>(std::ceil(volume_fraction * side * side / fibre_area));
  Xoshiro256PlusPlus rng(seed);
  const auto uniform = [&rng] { return static_cast<double>(rng.Next() >> 11) * 0x1.0p-53; };
  for (int64_t attempt = 0; attempt < max_attempts && packing.size() < wanted; ++attempt) {
    if (attempt % 65536 == 0 && control.ShouldStop()) return control.StopStatus();
    const Point2 p{uniform() * side, uniform() * side};
    if (packing.AcceptsCenter(p)) packing.Add(p);
  }
  return FibreReference{std::move(packing), fibre_radius};
}

}  // namespace disktune

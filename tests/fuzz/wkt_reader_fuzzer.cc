// libFuzzer target: WKT text as it comes in a CreateSession (session.domain.polygon.wkt). The
// reader must refuse bad text with a status, never crash; what it accepts has finite
// coordinates, and the polygon checks that follow (Domain::Polygonal) must not crash either.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "server/engine/domain/domain.h"
#include "server/engine/domain/wkt_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  absl::StatusOr<disktune::MultiPolygon> polygons = disktune::ReadWkt(text);
  if (!polygons.ok()) return 0;
  for (const disktune::Polygon& polygon : *polygons) {
    for (const disktune::Ring& ring : polygon.rings) {
      for (const disktune::Point2& p : ring) {
        if (!std::isfinite(p.x) || !std::isfinite(p.y)) __builtin_trap();
      }
    }
  }
  absl::StatusOr<disktune::Domain> domain = disktune::Domain::Polygonal(*std::move(polygons));
  if (domain.ok() && !(domain->area() > 0)) __builtin_trap();
  return 0;
}

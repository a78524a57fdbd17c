// Reads WKT POLYGON and MULTIPOLYGON text into plain polygons.
#ifndef DISKTUNE_SERVER_ENGINE_DOMAIN_WKT_READER_H_
#define DISKTUNE_SERVER_ENGINE_DOMAIN_WKT_READER_H_

#include <string_view>

#include "absl/status/statusor.h"
#include "server/engine/geometry/geometry.h"

namespace disktune {

// INVALID_ARGUMENT with the offending position when the text is not WKT of these two kinds.
// Checks syntax and finiteness only; Domain::Polygonal checks the geometry.
absl::StatusOr<MultiPolygon> ReadWkt(std::string_view wkt);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_DOMAIN_WKT_READER_H_

#include "server/engine/wkt_reader.h"

namespace disktune {
absl::StatusOr<MultiPolygon> ReadWkt(std::string_view) {
  return absl::UnimplementedError("ReadWkt: stub");
}
}  // namespace disktune

#include "server/engine/domain.h"

#include <cmath>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "server/engine/wkt_reader.h"

namespace disktune {

struct Domain::EdgeIndex {};

Domain::~Domain() = default;

absl::StatusOr<Domain> Domain::PeriodicSquare(double side) {
  if (!std::isfinite(side) || side <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("periodic square side ", side, " must be finite and > 0"));
  }
  Domain d;
  d.periodic_ = true;
  d.side_ = side;
  d.area_ = side * side;
  d.bbox_ = Box2{{0, 0}, {side, side}};
  return d;
}

absl::StatusOr<Domain> Domain::Polygonal(MultiPolygon) {
  return absl::UnimplementedError("Domain::Polygonal: not implemented yet");
}

absl::StatusOr<Domain> Domain::FromWkt(std::string_view wkt) {
  absl::StatusOr<MultiPolygon> polygons = ReadWkt(wkt);
  if (!polygons.ok()) return polygons.status();
  return Polygonal(*std::move(polygons));
}

std::vector<Point2> Domain::vertices() const {
  std::vector<Point2> out;
  for (const Polygon& polygon : polygons_) {
    for (const Ring& ring : polygon.rings) out.insert(out.end(), ring.begin(), ring.end());
  }
  return out;
}

bool Domain::Contains(Point2 p) const {
  if (periodic_) return p.x >= 0 && p.x < side_ && p.y >= 0 && p.y < side_;
  return false;
}

namespace {
// The representative of t in [-side/2, side/2].
double MinimumImage(double t, double side) { return t - side * std::nearbyint(t / side); }
// t mapped into [0, side): fmod keeps the error tiny, and a tiny negative value rounding
// up to exactly `side` is folded back to 0.
double WrapCoordinate(double t, double side) {
  double w = std::fmod(t, side);
  if (w < 0) w += side;
  if (w >= side) w = 0;
  return w;
}
}  // namespace

Vector2 Domain::Displacement(Point2 from, Point2 to) const {
  Vector2 d = to - from;
  if (periodic_) {
    d.x = MinimumImage(d.x, side_);
    d.y = MinimumImage(d.y, side_);
  }
  return d;
}

Point2 Domain::Wrap(Point2 p) const {
  if (!periodic_) return p;
  return {WrapCoordinate(p.x, side_), WrapCoordinate(p.y, side_)};
}

BoxRelation Domain::Classify(const Box2& box) const {
  if (periodic_) return BoxRelation::kInside;
  return BoxRelation::kOutside;
}

void Domain::AppendClipVertices(const Box2& box, std::vector<Point2>* out) const {
  if (periodic_) {
    out->push_back(box.lo);
    out->push_back({box.hi.x, box.lo.y});
    out->push_back(box.hi);
    out->push_back({box.lo.x, box.hi.y});
    return;
  }
}

std::string Domain::ToString() const {
  if (periodic_) return absl::StrCat("periodic square of side ", side_);
  return "POLYGON EMPTY";
}

}  // namespace disktune

// The domain D of a packing: a periodic square (torus) or a polygon with holes.
#ifndef DISKTUNE_SERVER_ENGINE_DOMAIN_DOMAIN_H_
#define DISKTUNE_SERVER_ENGINE_DOMAIN_DOMAIN_H_

#include <cmath>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/functional/function_ref.h"
#include "absl/status/statusor.h"
#include "server/engine/geometry/geometry.h"

namespace disktune {

// How a box lies relative to D.
enum class BoxRelation { kOutside, kInside, kCrossesBoundary };

class Domain {
 public:
  // [0, side)^2 with opposite edges identified. side must be finite and > 0.
  static absl::StatusOr<Domain> PeriodicSquare(double side);
  // A validated polygon set: rings closed or not (a repeated last vertex is dropped),
  // each ring with >= 3 distinct vertices, no self-intersection, no ring crossing another,
  // holes inside their outer ring, polygons disjoint, non-zero area, finite coordinates.
  // Orientation is normalised (outer counter-clockwise, holes clockwise).
  static absl::StatusOr<Domain> Polygonal(MultiPolygon polygons);
  // Parses WKT POLYGON or MULTIPOLYGON, then as Polygonal().
  static absl::StatusOr<Domain> FromWkt(std::string_view wkt);

  Domain(const Domain&) = default;
  Domain& operator=(const Domain&) = default;
  Domain(Domain&&) noexcept = default;
  Domain& operator=(Domain&&) noexcept = default;
  ~Domain();

  bool periodic() const { return periodic_; }
  // Torus side length (0 for polygons).
  double side() const { return side_; }
  double area() const { return area_; }
  // Torus: [0, side]^2; polygon: bounding box of its vertices.
  const Box2& bounding_box() const { return bbox_; }
  // Empty for the torus.
  const MultiPolygon& polygons() const { return polygons_; }
  // Every boundary edge (empty for the torus).
  const std::vector<Segment2>& boundary() const { return boundary_; }
  // Every polygon vertex (empty for the torus).
  std::vector<Point2> vertices() const;

  // Closed membership: boundary points belong to D. Torus: p in [0, side)^2.
  bool Contains(Point2 p) const;
  // The shortest vector from `from` to `to` (minimum image on the torus). Inline: the neighbour
  // searches call it for every candidate.
  Vector2 Displacement(Point2 from, Point2 to) const {
    Vector2 d = to - from;
    if (periodic_) {
      d.x = MinimumImage(d.x);
      d.y = MinimumImage(d.y);
    }
    return d;
  }
  double SquaredDistance(Point2 a, Point2 b) const { return SquaredLength(Displacement(a, b)); }
  // Torus: p mapped into [0, side)^2; polygon: p unchanged.
  Point2 Wrap(Point2 p) const;

  // Where `box` lies relative to D, in time proportional to the boundary edges near it.
  BoxRelation Classify(const Box2& box) const;
  // Appends points of closure(box ∩ D) whose convex hull contains box ∩ D: the box corners in D,
  // the polygon vertices in the box and the crossings of boundary edges with the box edges.
  // A disk covers box ∩ D iff it covers all of them. Torus: the four corners.
  void AppendClipVertices(const Box2& box, std::vector<Point2>* out) const;
  // The same points, in the same order, passed to `visit` until it returns false; returns whether
  // every point was visited. A caller deciding whether one disk covers box ∩ D can stop at the
  // first point no candidate covers instead of clipping every edge of a jagged boundary.
  bool ForEachClipVertex(const Box2& box, absl::FunctionRef<bool(Point2)> visit) const;

  // The indices into boundary() of the edges that may meet `box`, sorted and unique: every edge
  // meeting the box is among them (torus: none). Edge k starts at vertices()[k], so the polygon
  // vertices in the box are the first ends of these edges.
  void EdgesNear(const Box2& box, std::vector<int32_t>* edges) const;
  // The indices into boundary() of the edges closer than `dist` to p, sorted (torus: none).
  void EdgesWithin(Point2 p, double dist, std::vector<int32_t>* edges) const;

  // WKT of the polygons, or a description of the torus.
  std::string ToString() const;

 private:
  struct EdgeIndex;  // a bucket grid of boundary edges, for local queries
  Domain() = default;
  // The representative of t in [-side/2, side/2]. Differences of wrapped points lie in
  // (-side, side), where one shift suffices; nearbyint handles anything farther.
  double MinimumImage(double t) const {
    if (t > half_side_) {
      t -= side_;
    } else if (t < -half_side_) {
      t += side_;
    } else {
      return t;
    }
    if (t > half_side_ || t < -half_side_) t -= side_ * std::nearbyint(t / side_);
    return t;
  }

  bool periodic_ = false;
  double side_ = 0;
  double half_side_ = 0;
  double area_ = 0;
  Box2 bbox_;
  MultiPolygon polygons_;
  std::vector<Segment2> boundary_;
  std::shared_ptr<const EdgeIndex> index_;  // immutable, shared between copies
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_DOMAIN_DOMAIN_H_

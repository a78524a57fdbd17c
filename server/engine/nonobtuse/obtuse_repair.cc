#include "server/engine/nonobtuse/obtuse_repair.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numbers>
#include <optional>

#include "server/engine/base/status_macros.h"
#include "server/engine/geometry/obtuse.h"
#include "server/engine/nonobtuse/sharp_corners.h"
#include "server/engine/phases/eject_void_diameter.h"
#include "server/engine/phases/inject_void_diameter.h"

namespace disktune {
namespace {

// A moved centre covers its void corners a little inside its radius, so that the eps predicates
// still hold after round-off (as the attractor does).
constexpr double kCoverShrink = 1 - 4 * kEps;
// How far past the opposite edge's circle a relocation pushes the obtuse vertex, as fractions of
// the circle's radius: the first that is accepted is kept.
constexpr double kPushes[] = {0.02, 0.08, 0.2};
// The same for a resampling that starts from a disk beside a boundary sub-segment (Repair).
constexpr double kApexPushes[] = {0.01, 0.04, 0.1};
// The distances, in radii of the pinned disk, of the disks a fan draw starts from (Repair).
constexpr double kFanReaches[] = {1.15, 1.35, 1.6};
// A fan's triangles at a pinned disk: about this angle each.
constexpr double kFanAngleDeg = 60;
// Relocations of a resampling's new disks before it is judged (Polish).
constexpr int kPolishRounds = 8;
// Relocations to a right angle at a pinned disk (Relocate) from this effort on: earlier passes
// leave those triangles to the fan draws, which give the disk a second interior neighbour and so
// keep more disks (offered on every pass, the right angles cost 0.5 to 1.5 % more of the
// vertices on the polygons in nonobtuse_figures; from effort 5, none).
constexpr int kRightAngleFromEffort = 5;
// At most this many disks hold a circumcentre in an injection (a maximal packing has about 3).
constexpr size_t kMaxHolders = 8;

Point2 Circumcenter(const MeshFace& f) {
  const Point2 a = f.corner[0];
  const Vector2 u = f.corner[1] - a, w = f.corner[2] - a;
  const double d = 2 * Cross(u, w);
  const double uu = SquaredLength(u), ww = SquaredLength(w);
  return {a.x + (w.y * uu - u.y * ww) / d, a.y + (u.x * ww - w.x * uu) / d};
}

Vector2 Unit(Vector2 v) {
  const double len = Length(v);
  return len > 0 ? (1 / len) * v : Vector2{};
}

// The unit directions of the boundary at point p (a polygon vertex or a point of an edge): the
// edge leaving p and the edge arriving, the domain's angle running counter-clockwise from the
// first to the second. False when p is on no edge.
bool BoundaryRays(const Domain& domain, Point2 p, Vector2* leaving, Vector2* arriving) {
  const Box2& box = domain.bounding_box();
  const double tiny = kOnBoundarySlack * std::max(box.width(), box.height());
  std::vector<int32_t> edges;
  domain.EdgesWithin(p, tiny, &edges);
  std::optional<Vector2> out, in;
  for (const int32_t k : edges) {
    const Segment2& s = domain.boundary()[static_cast<size_t>(k)];
    if (SquaredDistance(p, s.b) > tiny * tiny) out = Unit(s.b - p);
    if (SquaredDistance(p, s.a) > tiny * tiny) in = Unit(s.a - p);
  }
  if (!out.has_value() || !in.has_value()) return false;
  *leaving = *out;
  *arriving = *in;
  return true;
}

Vector2 Rotated(Vector2 v, double deg) {
  const double t = deg * std::numbers::pi / 180;
  return {v.x * std::cos(t) - v.y * std::sin(t), v.x * std::sin(t) + v.y * std::cos(t)};
}

// Unit directions that split the domain's angle at boundary point p into equal parts of about
// kFanAngleDeg, at least two; empty when p is on no edge.
std::vector<Vector2> FanDirections(const Domain& domain, Point2 p) {
  Vector2 leaving, arriving;
  if (!BoundaryRays(domain, p, &leaving, &arriving)) return {};
  const double angle_deg = CounterClockwiseAngleDeg(leaving, arriving);
  const int parts = std::max(2, static_cast<int>(std::lround(angle_deg / kFanAngleDeg)));
  std::vector<Vector2> fan;
  for (int k = 1; k < parts; ++k) fan.push_back(Rotated(leaving, angle_deg * k / parts));
  return fan;
}

// The disks a fan draw at pinned disk `p` starts from, fitted to its two boundary sub-segments:
// over each, the apex of an isosceles triangle whose legs are (1 + push) times the larger of r
// and the sub-segment over sqrt(2) (no closer than r to either end, and the apex angle at most 90
// degrees), and between them, when the angle left at p is wider than 90 degrees, disks 1.15 r
// out splitting it evenly. A straight boundary between two sub-segments near r long leaves room
// for about 60 degrees between the apexes, which the even fan's fixed directions miss. Empty when
// p's boundary neighbours are not found.
std::vector<Point2> ApexFanSeeds(const Packing& packing, int32_t p, double push) {
  const Point2 at = packing.center(p);
  Vector2 leaving, arriving;
  if (!BoundaryRays(packing.domain(), at, &leaving, &arriving)) return {};
  const double r = packing.radius(p);
  // The nearest pinned disk along each ray: the far end of that sub-segment.
  double along_leaving = 0, along_arriving = 0;
  packing.ForEachWithin(at, 2 * packing.max_radius() * (1 + 1e-9), [&](int32_t j, Vector2 d) {
    if (j == p || !packing.pinned(j)) return;
    const double len = Length(d);
    if (len <= 0) return;
    const auto nearer = [&](Vector2 ray, double* best) {
      if (Dot(d, ray) > len * (1 - 1e-9) && (*best == 0 || len < *best)) *best = len;
    };
    nearer(leaving, &along_leaving);
    nearer(arriving, &along_arriving);
  });
  if (along_leaving == 0 || along_arriving == 0) return {};
  const double angle_deg = CounterClockwiseAngleDeg(leaving, arriving);
  const auto apex = [&](double base, double* turn_deg) {
    const double leg = std::max(r, base / std::numbers::sqrt2) * (1 + push);
    *turn_deg = std::acos(std::min(1.0, base / (2 * leg))) * 180 / std::numbers::pi;
    return leg;
  };
  double turn_leaving, turn_arriving;
  const double leg_leaving = apex(along_leaving, &turn_leaving);
  const double leg_arriving = apex(along_arriving, &turn_arriving);
  const double middle_deg = angle_deg - turn_leaving - turn_arriving;
  if (middle_deg < 0) return {};
  std::vector<Point2> seeds{at + leg_leaving * Rotated(leaving, turn_leaving)};
  const int parts = static_cast<int>(std::ceil(middle_deg / 90 - 1e-9));
  for (int k = 1; k < parts; ++k) {
    seeds.push_back(at + 1.15 * r * Rotated(leaving, turn_leaving + middle_deg * k / parts));
  }
  seeds.push_back(at + leg_arriving * Rotated(arriving, -turn_arriving));
  return seeds;
}

// Whether pinned disk o lies on a straight stretch of the boundary (its two rays opposite) with
// c as its one neighbour in the mesh that is not pinned.
bool OnlyInteriorNeighbourOnStraightBoundary(const Packing& packing, const LiveTriangulation& mesh,
                                             int32_t o, int32_t c) {
  if (!packing.pinned(o)) return false;
  Vector2 leaving, arriving;
  if (!BoundaryRays(packing.domain(), packing.center(o), &leaving, &arriving)) return false;
  if (Dot(leaving, arriving) > -1 + 1e-12) return false;
  bool only_c = true;
  const int32_t single[1] = {o};
  mesh.ForEachFaceAround(packing, single, [&](const MeshFace& f) {
    for (const int32_t v : f.vertex) only_c = only_c && (v == o || v == c || packing.pinned(v));
  });
  return only_c;
}

}  // namespace

int ObtuseCorner(const MeshFace& face, double* largest_deg) {
  // The largest angle faces the longest edge: one atan2 a face instead of three (the pass's scan
  // of every face was a quarter of a 10^6-disk tuning).
  int best = 0;
  double longest = -1;
  for (int k = 0; k < 3; ++k) {
    const double opposite = SquaredLength(face.corner[(k + 2) % 3] - face.corner[(k + 1) % 3]);
    if (opposite > longest) longest = opposite, best = k;
  }
  const Point2 o = face.corner[best], a = face.corner[(best + 1) % 3],
               b = face.corner[(best + 2) % 3];
  // At most 90 degrees: not obtuse, and without the angle asked for no atan2 is needed.
  if (largest_deg == nullptr && Dot(a - o, b - o) >= 0) return -1;
  const double largest = CornerAngleDeg(o, a, b);
  if (largest_deg != nullptr) *largest_deg = largest;
  return IsObtuseLargestAngle(largest) ? best : -1;
}

absl::StatusOr<ObtuseRepair> ObtuseRepair::Create(const Packing& packing,
                                                  const ObtuseRepairOptions& options) {
  ASSIGN_OR_RETURN(VoidCornerFinder finder,
                   VoidCornerFinder::Create(packing.domain(), packing.max_radius()));
  ASSIGN_OR_RETURN(NeighborAttractorEjection attractor, NeighborAttractorEjection::Create(packing));
  return ObtuseRepair(std::move(finder), std::move(attractor), options);
}

double ObtuseRepair::FaceReach(const Packing& packing, double d) const {
  // Every face a change alters has its circumcircle through or around a changed point, and a
  // maximal packing's Delaunay circles have radius <= r_max. Constrained faces along the boundary
  // may have larger circles: a wider margin there.
  const double r = packing.max_radius();
  return d + (packing.domain().periodic() ? 2 * r * (1 + 1e-6) : 4 * r);
}

ObtuseTally ObtuseRepair::TallyNear(const Packing& packing, const LiveTriangulation& mesh, Point2 x,
                                    double reach) const {
  vertices_.clear();
  packing.ForEachWithin(x, reach, [&](int32_t j, Vector2) { vertices_.push_back(j); });
  ObtuseTally tally;
  // The extreme angles are found by their cosines (a face's largest angle faces its longest edge,
  // its smallest its shortest) and turned into degrees once: an atan2 for each corner of the
  // hundreds of faces a resampling tallies was a quarter of its time.
  std::array<Point2, 3> widest{}, narrowest{};
  double widest_cos = 2, narrowest_cos = -2;
  mesh.ForEachFaceAround(packing, vertices_, [&](const MeshFace& face) {
    std::array<double, 3> opposite;
    for (int k = 0; k < 3; ++k) {
      opposite[k] = SquaredLength(face.corner[(k + 2) % 3] - face.corner[(k + 1) % 3]);
    }
    const auto corner_cos = [&](int k) {
      const Vector2 u = face.corner[(k + 1) % 3] - face.corner[k];
      const Vector2 w = face.corner[(k + 2) % 3] - face.corner[k];
      return Dot(u, w) / std::sqrt(SquaredLength(u) * SquaredLength(w));
    };
    const auto corner_triple = [&](int k) {
      return std::array<Point2, 3>{face.corner[k], face.corner[(k + 1) % 3],
                                   face.corner[(k + 2) % 3]};
    };
    const auto longest =
        static_cast<int>(std::max_element(opposite.begin(), opposite.end()) - opposite.begin());
    const auto shortest =
        static_cast<int>(std::min_element(opposite.begin(), opposite.end()) - opposite.begin());
    if (const double c = corner_cos(longest); c < widest_cos) {
      widest_cos = c;
      widest = corner_triple(longest);
    }
    if (const double c = corner_cos(shortest); c > narrowest_cos) {
      narrowest_cos = c;
      narrowest = corner_triple(shortest);
    }
    // ObtuseCorner's dot test leaves acute faces without an atan2; its corner is `longest`.
    if (ObtuseCorner(face) >= 0) {
      const std::array<Point2, 3> o = corner_triple(longest);
      ++tally.count;
      tally.excess_deg += CornerAngleDeg(o[0], o[1], o[2]) - 90;
    }
  });
  if (widest_cos <= 1) tally.max_deg = CornerAngleDeg(widest[0], widest[1], widest[2]);
  if (narrowest_cos >= -1) {
    tally.min_deg = CornerAngleDeg(narrowest[0], narrowest[1], narrowest[2]);
  }
  return tally;
}

bool ObtuseRepair::Placeable(const Packing& packing, const LiveTriangulation& mesh, Point2 x,
                             int32_t moving) const {
  const Domain& domain = packing.domain();
  if (!domain.periodic() && !domain.Contains(x)) return false;
  return packing.AcceptsCenter(x, moving) && mesh.CanPlace(packing, x);
}

bool ObtuseRepair::CoversVoid(const Packing& packing, Point2 x) const {
  if (void_.corners.empty()) return true;
  const bool uniform = packing.sizing().uniform();
  const double r =
      uniform ? packing.max_radius() : packing.sizing().Radius(finder_.domain().Wrap(x));
  const LocalDisk candidate{-1, x, r * kCoverShrink};
  for (const Point2& c : void_.corners) {
    if (!StrictlyInside(c, candidate)) return false;
  }
  return uniform || finder_.CoversVoid(void_, std::span<const LocalDisk>(&candidate, 1), false);
}

bool ObtuseRepair::Relocate(Packing& packing, LiveTriangulation& mesh, int32_t c,
                            const MeshFace& face, int obtuse, int effort, TuningRng& rng,
                            RepairOutcome* out) {
  if (packing.pinned(c) || !mesh.Mobile(c)) return false;
  const int32_t single[1] = {c};
  finder_.Find(packing, single, &void_);
  if (void_.circle_points) return false;
  const Domain& domain = packing.domain();
  const Point2 pc = packing.center(c);
  // The face in c's frame (the void's: c at its stored position).
  int kc = 0;
  while (kc < 3 && face.vertex[kc] != c) ++kc;
  if (kc == 3) return false;
  const Vector2 shift = pc - face.corner[kc];
  const auto local = [&](int k) { return face.corner[k] + shift; };

  std::vector<Point2> candidates;
  std::optional<Point2> right_angle;
  // Whether c at y makes the targeted angle at most 90 degrees (the others staying).
  std::function<bool(Point2)> fixes;
  if (kc == obtuse) {
    // Out of the circle on the opposite edge: there the angle at c is at most 90 degrees.
    const Point2 a = local((kc + 1) % 3), b = local((kc + 2) % 3);
    const Point2 m{(a.x + b.x) / 2, (a.y + b.y) / 2};
    const double radius = Distance(a, b) / 2;
    const Vector2 u = Unit(pc - m);
    for (const double push : kPushes) candidates.push_back(m + (radius * (1 + push)) * u);
    fixes = [=](Point2 y) { return SquaredDistance(y, m) > radius * radius; };
  } else {
    // c is an end of the edge opposite the obtuse corner o: slide c until the angle at o is
    // acute, i.e. c - o has a positive component along the other edge from o.
    const Point2 o = local(obtuse);
    const int other = 3 - kc - obtuse;
    const Vector2 w = Unit(local(other) - o);
    const double along = Dot(pc - o, w);
    for (const double push : kPushes) {
      candidates.push_back(pc + (push * Distance(pc, o) - along) * w);
    }
    // Last of all (below), the right angle itself: at a pinned disk on a straight boundary with
    // c its one interior neighbour, the two angles c makes there sum to 180 degrees, so 90 and
    // 90 is the one non-obtuse pair, which every push past it misses. Only there, and only on
    // late passes (kRightAngleFromEffort).
    if (effort >= kRightAngleFromEffort &&
        OnlyInteriorNeighbourOnStraightBoundary(packing, mesh, face.vertex[obtuse], c)) {
      right_angle = pc - along * w;
    }
    fixes = [=](Point2 y) { return Dot(y - o, w) > 0; };
  }
  // Then positions that still cover c's void, uniform in the region that does (sifted disks),
  // kept when they mend the targeted angle; more of them on later passes (`effort`).
  Box2 box;
  const double r = packing.max_radius();
  if (!void_.corners.empty() && DiskIntersectionBox(void_.corners, r * kCoverShrink, &box)) {
    const int draws = options_.relocation_samples * effort;
    for (int k = 0; k < draws; ++k) {
      const Point2 y{UniformReal(rng, box.lo.x, box.hi.x), UniformReal(rng, box.lo.y, box.hi.y)};
      if (fixes(y) && CoversVoid(packing, y)) candidates.push_back(y);
    }
  }
  if (right_angle.has_value()) candidates.push_back(*right_angle);

  // Every candidate lies within 2 r_max of c (it covers c's void corners, which c covers).
  const double reach = FaceReach(packing, 2 * r);
  bool tallied = false;
  ObtuseTally before;
  for (const Point2& y : candidates) {
    if (SquaredDistance(y, pc) > 4 * r * r) continue;
    const Point2 stored = domain.Wrap(y);
    if (!CoversVoid(packing, y) || !Placeable(packing, mesh, stored, c)) continue;
    if (!tallied) {
      before = TallyNear(packing, mesh, pc, reach);
      tallied = true;
    }
    packing.Move(c, stored);
    mesh.Moved(packing, c);
    if (mesh.valid()) {
      const ObtuseTally after = TallyNear(packing, mesh, pc, reach);
      if (after.Improves(before)) {
        out->kind = RepairKind::kRelocation;
        out->attempt = {.applied = true, .moved = 1};
        out->obtuse_change = after.count - before.count;
        return true;
      }
    }
    packing.Move(c, pc);
    mesh.Moved(packing, c);
  }
  return false;
}

bool ObtuseRepair::Relax(Packing& packing, LiveTriangulation& mesh, int32_t c, RepairOutcome* out) {
  const Domain& domain = packing.domain();
  if (!domain.periodic() || packing.pinned(c) || !mesh.Mobile(c)) return false;
  const Point2 pc = packing.center(c);
  // The cell: the circumcentres of c's faces, in the order met around it (counter-clockwise),
  // in c's frame.
  std::vector<Point2> cell;
  std::vector<int32_t> neighbours;
  const int32_t single[1] = {c};
  mesh.ForEachFaceAround(packing, single, [&](const MeshFace& f) {
    int kc = 0;
    while (kc < 2 && f.vertex[kc] != c) ++kc;
    cell.push_back(Circumcenter(f) + (pc - f.corner[kc]));
    neighbours.push_back(f.vertex[(kc + 1) % 3]);
  });
  if (cell.size() < 3) return false;
  double area2 = 0;
  Vector2 moment{0, 0};
  for (size_t i = 0; i < cell.size(); ++i) {
    const Vector2 a = cell[i] - pc, b = cell[(i + 1) % cell.size()] - pc;
    const double w = Cross(a, b);
    area2 += w;
    moment = moment + w * (a + b);
  }
  if (!(area2 > 0)) return false;
  const Vector2 to_centroid = (1 / (3 * area2)) * moment;
  finder_.Find(packing, single, &void_);
  if (void_.circle_points) return false;
  // A move of c changes only faces around c and its old neighbours (the removal's new faces have
  // only those as vertices, the insertion's have c): their obtuse count before and after.
  vertices_.assign(1, c);
  for (const int32_t j : neighbours) {
    if (std::find(vertices_.begin(), vertices_.end(), j) == vertices_.end()) vertices_.push_back(j);
  }
  const auto obtuse_around = [&] {
    int64_t count = 0;
    mesh.ForEachFaceAround(packing, vertices_,
                           [&](const MeshFace& f) { count += ObtuseCorner(f) >= 0 ? 1 : 0; });
    return count;
  };
  const int64_t before = obtuse_around();
  for (const double step : {1.0, 0.5, 0.25}) {
    const Point2 y = pc + step * to_centroid;
    const Point2 stored = domain.Wrap(y);
    if (!CoversVoid(packing, y) || !Placeable(packing, mesh, stored, c)) continue;
    packing.Move(c, stored);
    mesh.Moved(packing, c);
    if (mesh.valid()) {
      const int64_t after = obtuse_around();
      if (after <= before) {
        out->kind = RepairKind::kRelocation;
        out->attempt = {.applied = true, .moved = 1};
        out->obtuse_change = after - before;
        return true;
      }
    }
    packing.Move(c, pc);
    mesh.Moved(packing, c);
  }
  return false;
}

bool ObtuseRepair::Eject(Packing& packing, LiveTriangulation& mesh, int32_t p, TuningRng& rng,
                         RepairOutcome* out) {
  if (packing.pinned(p) || !mesh.Mobile(p)) return false;
  const Point2 pc = packing.center(p);
  const double rp = packing.radius(p);
  // The neighbours move towards p, which they overlap: every change is within 2 r_max of p.
  const double reach = FaceReach(packing, 2 * packing.max_radius());
  const ObtuseTally before = TallyNear(packing, mesh, pc, reach);
  const int32_t single[1] = {p};
  finder_.Find(packing, single, &void_);
  undo_.clear();
  const auto undo_moves = [&] {
    for (auto it = undo_.rbegin(); it != undo_.rend(); ++it) {
      packing.Move(it->first, it->second);
      mesh.Moved(packing, it->first);
    }
    undo_.clear();
  };
  bool covered = void_.corners.empty() && !void_.circle_points;
  if (!covered) {
    std::vector<int32_t> neighbours;
    packing.ForEachWithin(pc, rp + packing.max_radius(), [&](int32_t j, Vector2 d) {
      const double touch = rp + packing.radius(j);
      if (j != p && SquaredLength(d) < touch * touch && !packing.pinned(j) && mesh.Mobile(j)) {
        neighbours.push_back(j);
      }
    });
    for (size_t i = neighbours.size(); i > 1; --i) {
      std::swap(neighbours[i - 1], neighbours[UniformIndex(rng, i)]);
    }
    for (const int32_t q : neighbours) {
      Point2 target;
      if (!attractor_.AttractedPosition(packing, p, q, nullptr, &target)) continue;
      if (!mesh.CanPlace(packing, target)) continue;
      undo_.emplace_back(q, packing.center(q));
      packing.Move(q, target);
      mesh.Moved(packing, q);
      if (!mesh.valid()) break;
      finder_.Find(packing, single, &void_);
      if (void_.corners.empty() && !void_.circle_points) {
        covered = true;
        break;
      }
    }
  }
  if (!covered || !mesh.valid()) {
    undo_moves();
    return false;
  }
  const auto last = static_cast<int32_t>(packing.size()) - 1;
  mesh.Removing(packing, p);
  packing.Remove(p);
  for (auto& [q, old] : undo_) {
    if (q == last) q = p;  // the last disk took p's index
  }
  if (mesh.valid()) {
    const ObtuseTally after = TallyNear(packing, mesh, pc, reach);
    if (after.Improves(before)) {
      out->kind = RepairKind::kEjection;
      out->attempt = {.applied = true, .ejected = 1, .moved = static_cast<int32_t>(undo_.size())};
      out->obtuse_change = after.count - before.count;
      undo_.clear();
      return true;
    }
  }
  const int32_t back = packing.Add(pc);
  mesh.Added(packing, back);
  undo_moves();
  return false;
}

std::vector<Point2> ObtuseRepair::RemoveHolders(Packing& packing, LiveTriangulation& mesh,
                                                std::vector<int32_t>& holders) {
  std::vector<Point2> removed;
  std::sort(holders.begin(), holders.end(), std::greater<>());
  // Largest index first: each removal's swap then moves a disk that is not a holder.
  for (const int32_t h : holders) {
    removed.push_back(packing.center(h));
    mesh.Removing(packing, h);
    packing.Remove(h);
  }
  added_.clear();
  return removed;
}

bool ObtuseRepair::UndoReplacement(Packing& packing, LiveTriangulation& mesh,
                                   std::span<const Point2> removed) {
  for (auto it = added_.rbegin(); it != added_.rend(); ++it) {
    mesh.Removing(packing, *it);
    packing.Remove(*it);
  }
  added_.clear();
  for (const Point2 p : removed) mesh.Added(packing, packing.Add(p));
  return false;
}

bool ObtuseRepair::KeepReplacement(RepairKind kind, size_t taken_count, int64_t obtuse_change,
                                   RepairOutcome* out) {
  const auto put = static_cast<int32_t>(added_.size());
  const auto taken = static_cast<int32_t>(taken_count);
  out->kind = kind;
  out->attempt = {.applied = true,
                  .injected = std::max(0, put - taken),
                  .ejected = std::max(0, taken - put),
                  .moved = std::min(put, taken)};
  out->obtuse_change = obtuse_change;
  added_.clear();
  return true;
}

bool ObtuseRepair::Inject(Packing& packing, LiveTriangulation& mesh, const MeshFace& face,
                          int obtuse, TuningRng& rng, RepairOutcome* out) {
  const Domain& domain = packing.domain();
  const int32_t c = face.vertex[obtuse];
  const Point2 v_stored =
      domain.Wrap(Circumcenter(face) + (packing.center(c) - face.corner[obtuse]));
  if (!domain.periodic() && !domain.Contains(v_stored)) return false;
  // The disks that hold the circumcentre make way for the new disk.
  std::vector<int32_t> holders;
  bool fixed = false;
  packing.ForEachWithin(v_stored, packing.max_radius(), [&](int32_t j, Vector2 d) {
    const double rj = packing.radius(j) * (1 - kEps);
    if (SquaredLength(d) >= rj * rj) return;
    holders.push_back(j);
    fixed = fixed || packing.pinned(j) || !mesh.Mobile(j);
  });
  if (fixed || holders.size() > kMaxHolders) return false;
  const double reach = FaceReach(packing, 2 * packing.max_radius());
  const ObtuseTally before = TallyNear(packing, mesh, v_stored, reach);
  const bool uniform = packing.sizing().uniform();
  Point2 reference = v_stored;
  if (!holders.empty()) {
    finder_.Find(packing, holders, &void_);
    reference = void_.reference;
  } else {
    void_.corners.clear();
  }
  const Point2 v_local = finder_.ToLocal(reference, v_stored);
  const std::vector<Point2> removed = RemoveHolders(packing, mesh, holders);
  const auto undo = [&] { return UndoReplacement(packing, mesh, removed); };
  if (!Placeable(packing, mesh, v_stored, -1)) return undo();
  added_.push_back(packing.Add(v_stored));
  mesh.Added(packing, added_.back());
  if (!holders.empty()) {
    finder_.AddRemaining(&void_, {added_.back(), v_local, packing.radius(added_.back())});
    const auto radius_at = [&](Point2 x) { return packing.sizing().Radius(domain.Wrap(x)); };
    while (!void_.corners.empty()) {
      if (static_cast<int>(added_.size()) >= options_.max_new_disks) return undo();
      const Point2 x = void_.corners[DiameterCorner(void_.corners, uniform, radius_at, rng)];
      const Point2 stored = domain.Wrap(x);
      if (!Placeable(packing, mesh, stored, -1)) return undo();
      added_.push_back(packing.Add(stored));
      mesh.Added(packing, added_.back());
      finder_.AddRemaining(&void_, {added_.back(), x, packing.radius(added_.back())});
    }
  }
  if (!mesh.valid()) return undo();
  const ObtuseTally after = TallyNear(packing, mesh, v_stored, reach);
  if (!after.Improves(before)) return undo();
  return KeepReplacement(RepairKind::kInjection, holders.size(), after.count - before.count, out);
}

bool ObtuseRepair::Resample(Packing& packing, LiveTriangulation& mesh, const MeshFace& face,
                            int obtuse, double reach_radii, int slack, bool at_vertex,
                            std::span<const Point2> seeds, TuningRng& rng, RepairOutcome* out) {
  const Domain& domain = packing.domain();
  const double r = packing.max_radius();
  const int32_t c = face.vertex[obtuse];
  const Vector2 shift = packing.center(c) - face.corner[obtuse];  // face frame to stored
  const Point2 center = at_vertex        ? packing.center(c)
                        : !seeds.empty() ? domain.Wrap(seeds.front() + shift)
                                         : domain.Wrap(Circumcenter(face) + shift);
  std::vector<int32_t> holders;
  // In radii at the triangle (with variable sizing r_max would take in far too many disks).
  const double r_here = packing.sizing().uniform() ? r : packing.sizing().Radius(center);
  packing.ForEachWithin(center, reach_radii * r_here, [&](int32_t j, Vector2) {
    if (!packing.pinned(j) && mesh.Mobile(j)) holders.push_back(j);
  });
  if (holders.empty() || holders.size() > static_cast<size_t>(options_.resampling_disks)) {
    return false;
  }
  const bool all_vertices_drawn = std::all_of(
      face.vertex.begin(), face.vertex.end(),
      [&](int32_t v) { return std::find(holders.begin(), holders.end(), v) != holders.end(); });
  const double reach = FaceReach(packing, (reach_radii + 2) * r);
  const ObtuseTally before = TallyNear(packing, mesh, center, reach);
  finder_.Find(packing, holders, &void_);
  const Point2 reference = void_.reference;
  std::sort(holders.begin(), holders.end(), std::greater<>());
  std::vector<double> removed_radius;
  for (const int32_t h : holders) removed_radius.push_back(packing.radius(h));
  const std::vector<Point2> stored_removed = RemoveHolders(packing, mesh, holders);
  std::vector<Point2> removed;  // local coordinates (the void's frame)
  for (const Point2 p : stored_removed) removed.push_back(finder_.ToLocal(reference, p));
  const auto undo = [&] { return UndoReplacement(packing, mesh, stored_removed); };
  // Beside a boundary sub-segment (a seeded draw), a centre closer to the boundary than r/2 would
  // see a sub-segment at least r long under more than 90 degrees (for equal disks; with variable
  // radii r is taken at the draw, a rule of thumb): such draws, fill included, are given up.
  const double clearance = seeds.empty() ? 0 : 0.5 * r_here;
  const auto place = [&](Point2 local) {
    const Point2 stored = domain.Wrap(local);
    if (clearance > 0) {
      domain.EdgesWithin(stored, clearance, &edges_);
      if (!edges_.empty()) return false;
    }
    if (!Placeable(packing, mesh, stored, -1)) return false;
    added_.push_back(packing.Add(stored));
    mesh.Added(packing, added_.back());
    finder_.AddRemaining(&void_, {added_.back(), local, packing.radius(added_.back())});
    return true;
  };
  for (const Point2 seed : seeds) {
    if (!place(finder_.ToLocal(reference, domain.Wrap(seed + shift)))) return undo();
  }
  // Darts uniform over the removed disks: those in no disk left start the new configuration.
  const int darts = 2 * static_cast<int>(removed.size());
  for (int k = 0; k < darts && !void_.corners.empty(); ++k) {
    const size_t i = UniformIndex(rng, removed.size());
    const Point2 o = removed[i];
    const double ri = removed_radius[i];
    const Vector2 d{UniformReal(rng, -ri, ri), UniformReal(rng, -ri, ri)};
    if (SquaredLength(d) >= ri * ri) continue;
    const Point2 x = o + d;
    if (!domain.periodic() && !domain.Contains(domain.Wrap(x))) continue;
    place(x);
  }
  const bool uniform = packing.sizing().uniform();
  const auto radius_at = [&](Point2 x) { return packing.sizing().Radius(domain.Wrap(x)); };
  while (!void_.corners.empty()) {
    if (added_.size() >= 2 * holders.size() + 4) return undo();
    if (!place(void_.corners[DiameterCorner(void_.corners, uniform, radius_at, rng)])) {
      return undo();
    }
  }
  if (!mesh.valid()) return undo();
  Polish(packing, mesh, rng);
  const ObtuseTally after = TallyNear(packing, mesh, center, reach);
  // A kick: the triangle's vertices all drawn again, at most `slack` more obtuse triangles around
  // for the next passes' relocations to mend (a configuration no single move improves is left
  // that way).
  // Neither kind may make the region's worst angles worse than they were (or than 30 degrees,
  // the floor of a uniform maximal packing): a random draw next to pinned boundary disks can
  // leave slivers that no later pass mends.
  const bool kicked = slack > 0 && after.count <= before.count + slack && all_vertices_drawn &&
                      after.max_deg <= before.max_deg;
  if (after.min_deg < std::min(before.min_deg, 30.0)) return undo();
  if (!after.Improves(before) && !kicked) return undo();
  return KeepReplacement(RepairKind::kResampling, holders.size(), after.count - before.count, out);
}

void ObtuseRepair::Polish(Packing& packing, LiveTriangulation& mesh, TuningRng& rng) {
  RepairOutcome scratch;
  for (int round = 0; round < kPolishRounds; ++round) {
    // The first obtuse face around the new disks whose vertex among them relocation mends; the
    // faces are looked up again after each move (a move changes them).
    bool moved = false;
    std::vector<std::pair<MeshFace, int>> obtuse;
    mesh.ForEachFaceAround(packing, added_, [&](const MeshFace& f) {
      if (const int k = ObtuseCorner(f); k >= 0) obtuse.emplace_back(f, k);
    });
    for (const auto& [face, k] : obtuse) {
      // The obtuse vertex first, then the other two (as Repair).
      for (int j = 0; j < 3 && !moved; ++j) {
        const int32_t v = face.vertex[(k + j) % 3];
        if (std::find(added_.begin(), added_.end(), v) == added_.end()) continue;
        moved = Relocate(packing, mesh, v, face, k, 1, rng, &scratch);
      }
      if (moved) break;
    }
    if (!moved) return;
  }
}

RepairOutcome ObtuseRepair::Repair(Packing& packing, LiveTriangulation& mesh,
                                   const MeshFace& target, int obtuse, int effort, TuningRng& rng) {
  RepairOutcome out;
  // An ejection or injection that is undone puts its disks back at new indices (and moves the
  // last disk into the freed ones): after each, the face's vertices are found again by their
  // stored positions, which every undo restores.
  MeshFace face = target;
  std::array<Point2, 3> stored;
  for (int k = 0; k < 3; ++k) stored[k] = packing.center(face.vertex[k]);
  const auto refind = [&] {
    for (int k = 0; k < 3; ++k) {
      int32_t found = -1;
      packing.ForEachWithin(stored[k], kEps * packing.max_radius(), [&](int32_t j, Vector2) {
        if (packing.center(j) == stored[k]) found = j;
      });
      if (found < 0) return false;
      face.vertex[k] = found;
    }
    return true;
  };
  const int32_t c = face.vertex[obtuse];
  if (Relocate(packing, mesh, c, face, obtuse, effort, rng, &out)) return out;
  for (int k = 1; k < 3; ++k) {
    const int32_t v = face.vertex[(obtuse + k) % 3];
    if (Relocate(packing, mesh, v, face, obtuse, effort, rng, &out)) return out;
  }
  if (Eject(packing, mesh, c, rng, &out) || !refind()) return out;
  if (Inject(packing, mesh, face, obtuse, rng, &out) || !refind()) return out;
  // Last, the other vertices' ejection: it costs a disk, and the angle at c may go with it.
  for (int k = 1; k < 3; ++k) {
    if (Eject(packing, mesh, face.vertex[(obtuse + k) % 3], rng, &out) || !refind()) return out;
  }
  if (effort < options_.resampling_from_effort) return out;
  const int tries = options_.resampling_tries * effort;
  // The failed operations above may have renumbered disks (refind); a disk keeps its pin.
  const bool pinned = packing.pinned(face.vertex[obtuse]);
  // An obtuse angle at a mobile disk facing an edge of two pinned disks (a boundary sub-segment,
  // or a chord across a narrow part, where the seed below lands outside D and is refused): the
  // disk must stand just outside the edge's Thales circle, in a band that random darts rarely hit
  // when the sub-segment is near 2 r long. Draws that start from a disk there.
  if (!pinned && packing.pinned(face.vertex[(obtuse + 1) % 3]) &&
      packing.pinned(face.vertex[(obtuse + 2) % 3])) {
    const Point2 a = face.corner[(obtuse + 1) % 3], b = face.corner[(obtuse + 2) % 3];
    const Point2 m{(a.x + b.x) / 2, (a.y + b.y) / 2};
    Vector2 normal = Unit(Vector2{a.y - b.y, b.x - a.x});
    if (Dot(normal, face.corner[obtuse] - m) < 0) normal = -1.0 * normal;
    const double half = Distance(a, b) / 2;
    for (int k = 0; k < tries; ++k) {
      const Point2 seed = m + (half * (1 + kApexPushes[k % std::size(kApexPushes)])) * normal;
      const double reach_radii = 1.2 + 1.8 * k / tries;
      if (Resample(packing, mesh, face, obtuse, reach_radii, 0, false, {&seed, 1}, rng, &out) ||
          !refind()) {
        return out;
      }
    }
  }
  // An obtuse angle at a pinned disk: its fan of triangles needs more interior neighbours, each
  // angle at most 90 degrees (two at a straight boundary, where a single one leaves two right
  // angles at best). Draws that start from disks spread evenly over the fan.
  if (pinned && !packing.domain().periodic()) {
    const std::vector<Vector2> fan = FanDirections(packing.domain(), face.corner[obtuse]);
    for (int k = 0; k < tries && !fan.empty(); ++k) {
      // Every other draw from the apexes over the sub-segments (ApexFanSeeds).
      std::vector<Point2> seeds;
      if (k % 2 == 0) {
        seeds = ApexFanSeeds(packing, face.vertex[obtuse],
                             kApexPushes[(k / 2) % std::size(kApexPushes)]);
        // Stored positions, the face's frame on a polygon (only polygons have pinned disks).
      }
      if (seeds.empty()) {
        const double reach =
            kFanReaches[k % std::size(kFanReaches)] * packing.radius(face.vertex[obtuse]);
        for (const Vector2 d : fan) seeds.push_back(face.corner[obtuse] + reach * d);
      }
      if (Resample(packing, mesh, face, obtuse, 2.2 + 0.8 * k / tries, 0, true, seeds, rng, &out) ||
          !refind()) {
        return out;
      }
    }
  }
  // An obtuse angle at a pinned disk: every other draw is around that disk, whose fan of
  // triangles needs one more interior neighbour (the circumcentre lies beyond the long edge).
  for (int k = 0; k < tries; ++k) {
    const double reach_radii = 1.2 + 1.8 * k / tries;
    const bool at_vertex = pinned && k % 2 == 1;
    if (Resample(packing, mesh, face, obtuse, reach_radii, 0, at_vertex, {}, rng, &out) ||
        !refind()) {
      return out;
    }
  }
  // Then kicks: no better locally, but unstuck.
  if (effort < options_.kick_from_effort) return out;
  for (int k = 0; k < tries; ++k) {
    const double reach_radii = 1.0 + 0.6 * k / tries;
    const bool at_vertex = pinned && k % 2 == 1;
    if (Resample(packing, mesh, face, obtuse, reach_radii, 3, at_vertex, {}, rng, &out) ||
        !refind()) {
      return out;
    }
  }
  return out;
}

}  // namespace disktune

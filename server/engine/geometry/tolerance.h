// Every tolerance of the engine, named and explained in one place. Predicates take their slack
// from here, never from a bare literal, so that a reader can see which round-off each one absorbs
// and how they relate: kEps is what the guide verifies against; the others are far below it and
// only keep exact-in-theory computations (a crossing on two circles, a vertex on a segment) from
// being lost to the last bits of a double.
#ifndef DISKTUNE_SERVER_ENGINE_GEOMETRY_TOLERANCE_H_
#define DISKTUNE_SERVER_ENGINE_GEOMETRY_TOLERANCE_H_

namespace disktune {

// The relative tolerance of conflicts and coverage (guide section 2): two centres conflict when
// closer than min(r_i, r_j) (1 - kEps); a point is covered within r (1 + kEps).
inline constexpr double kEps = 1e-9;

// Relative round-off of one computed length or parameter (a few ulps of a chain of roughly ten
// operations): a crossing computed on a circle lies within r (1 + kRoundOff) of its centre, a
// crossing at a segment's end has a parameter within kRoundOff of [0, 1].
inline constexpr double kRoundOff = 1e-12;

// Orientation and area tests relative to the squared extent of the figure: below this the three
// points are collinear (1e-14) or the ring has no area (1e-13) for every purpose of the engine.
inline constexpr double kCollinearSlack = 1e-14;
inline constexpr double kZeroAreaSlack = 1e-13;

// A pinned boundary point lies on its edge within this, relative to the domain's bounding box
// (the round-off of a point a + t (b - a) grows with the coordinates, not with r).
inline constexpr double kOnBoundarySlack = 1e-11;

// Pads of bounding boxes and grid extents relative to their size, so that a point on the box
// edge falls inside after round-off of the cell arithmetic.
inline constexpr double kBoxPad = 1e-9;

// The smallest positive length used to keep a division or a grid side from being zero; far below
// kMinLength (geometry.h), so it never changes a result at the scales the engine accepts.
inline constexpr double kTinyLength = 1e-300;

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_GEOMETRY_TOLERANCE_H_

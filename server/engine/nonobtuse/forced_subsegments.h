// Boundary sub-segments beside which no valid packing has a non-obtuse mesh (issue 11's forced
// cases, with sharp_corners.h).
//
// Why: a boundary sub-segment AB (between consecutive pinned disks) is an edge of one triangle
// ABC of the constrained Delaunay mesh, on the domain's side. Let H be the open half of AB's
// Thales disk (the disk on AB as diameter, centre M, radius h) on that side. A centre X in H sees
// AB under more than 90 degrees, and when ABC is not obtuse at C its circumcircle holds all of H:
// X would be a vertex inside it, visible from ABC when no other boundary enters H, which the
// constrained Delaunay mesh excludes. So with such an X in H, the triangle on AB is obtuse.
// Maximality forces one when some point P of H closer than h - r_max to M (r_max over the sizing
// there) is covered by no pinned disk: a disk that covers P has its centre within r_max of P,
// hence within h of M, so in H, or across AB's line. The far side is certified empty of valid
// centres cell by cell (outside D, or inside a pinned disk's conflict radius), with margins that
// make the test exact for the whole cell. Only sub-segments longer than 2 r_max qualify: they
// occur where another boundary (the far side of a thin notch) covers the edge's middle.
#ifndef DISKTUNE_SERVER_ENGINE_NONOBTUSE_FORCED_SUBSEGMENTS_H_
#define DISKTUNE_SERVER_ENGINE_NONOBTUSE_FORCED_SUBSEGMENTS_H_

#include <cstdint>
#include <vector>

#include "server/engine/geometry/geometry.h"
#include "server/engine/packing/packing.h"

namespace disktune {

struct ForcedSubsegment {
  int32_t a = -1, b = -1;   // the pinned disks at its ends
  double length_radii = 0;  // its length over r_max there
  Point2 witness;           // a point of H that only a centre in H can cover
};

// The boundary sub-segments of a boundary-conforming `packing` beside which every valid packing
// with its pinned disks keeps an obtuse triangle (see above). Empty on the torus. Sub-segments that
// are chords (across a skipped polygon vertex) or whose half disk H meets other boundary are
// never reported: the test is sufficient, not necessary.
std::vector<ForcedSubsegment> SubsegmentsForcingObtuse(const Packing& packing);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_NONOBTUSE_FORCED_SUBSEGMENTS_H_

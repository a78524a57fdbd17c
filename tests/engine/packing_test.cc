#include "server/engine/packing/packing.h"

#include <gtest/gtest.h>

#include <vector>

#include "tests/engine/packing_test_util.h"

namespace disktune {
namespace {

TEST(PackingTest, PinnedFlagsFollowRemoveAndMove) {
  const Domain domain = FromWktFile("l_shape_holes.wkt");
  Packing packing(domain, *SizingFunction::Uniform(0.05)->BindTo(domain));
  packing.Add({0.5, 0.2});
  const size_t plain_bytes = packing.MemoryBytes();
  EXPECT_FALSE(packing.pinned(0));
  packing.AddPinned({0, 0});    // 1
  packing.Add({0.7, 0.2});      // 2
  packing.AddPinned({1, 0.4});  // 3
  EXPECT_EQ(packing.pinned_count(), 2);
  EXPECT_FALSE(packing.pinned(0));
  EXPECT_TRUE(packing.pinned(1));
  EXPECT_FALSE(packing.pinned(2));
  EXPECT_TRUE(packing.pinned(3));
  EXPECT_GT(packing.MemoryBytes(), plain_bytes);
  // Removing 0 moves the last (pinned) disk into index 0, with its flag.
  packing.Remove(0);
  EXPECT_EQ(packing.size(), 3);
  EXPECT_TRUE(packing.pinned(0));
  EXPECT_EQ(packing.center(0), (Point2{1, 0.4}));
  EXPECT_EQ(packing.pinned_count(), 2);
  packing.Move(2, {0.6, 0.3});
  EXPECT_FALSE(packing.pinned(2));
  packing.Remove(1);  // a pinned disk: the count follows
  EXPECT_EQ(packing.pinned_count(), 1);
  EXPECT_TRUE(packing.pinned(0));
  EXPECT_FALSE(packing.pinned(1));
}

// Exact lookups (reach 0) find a disk at a polygon vertex on the bounding box's upper sides,
// which the grid keeps in its last cells (the annulus's notch corners are its rightmost points):
// the tuner's passes look their targets up that way, and one such corner was never worked on again.
TEST(PackingTest, ExactLookupsFindDisksOnTheBoundingBoxsUpperSides) {
  const Domain annulus = FromWktFile("annulus_notch.wkt");
  const Domain l_shape = FromWktFile("l_shape_holes.wkt");
  for (const Domain* domain : {&annulus, &l_shape}) {
    Packing packing(*domain, *SizingFunction::Uniform(0.01)->BindTo(*domain));
    const Box2& box = domain->bounding_box();
    std::vector<Point2> corners;
    for (const Point2& v : domain->vertices()) {
      if (v.x == box.hi.x || v.y == box.hi.y || v.x == box.lo.x || v.y == box.lo.y) {
        corners.push_back(v);
      }
    }
    ASSERT_GE(corners.size(), 2u);
    for (const Point2& v : corners) packing.AddPinned(v);
    for (size_t i = 0; i < corners.size(); ++i) {
      int found = -1;
      packing.ForEachWithin(corners[i], 0, [&](int32_t j, Vector2) { found = j; });
      EXPECT_EQ(found, static_cast<int>(i)) << corners[i].x << " " << corners[i].y;
      found = -1;
      packing.ForEachInSquare(corners[i], 0, [&](int32_t j, Vector2) { found = j; });
      EXPECT_EQ(found, static_cast<int>(i)) << corners[i].x << " " << corners[i].y;
    }
  }
}

}  // namespace
}  // namespace disktune

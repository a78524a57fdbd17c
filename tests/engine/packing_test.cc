#include "server/engine/packing/packing.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace disktune

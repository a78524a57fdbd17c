// The checks on a StreamPoints stream's chunks, without a server: consecutive offsets, one total
// and one revision, whole disks, and the count at the end.
#include "client/points_stream.h"

#include <cstdint>
#include <initializer_list>

#include "gtest/gtest.h"

namespace disktune::cli {
namespace {

namespace v1 = disktune::v1;

v1::PointsChunk Chunk(int64_t offset, int64_t total, int64_t revision,
                      std::initializer_list<double> xyr) {
  v1::PointsChunk chunk;
  chunk.set_offset(offset);
  chunk.set_total(total);
  chunk.set_revision(revision);
  for (const double v : xyr) chunk.add_xyr(v);
  return chunk;
}

TEST(PointsStreamCheckTest, ConsecutiveChunksMakeTheWholeStream) {
  PointsStreamCheck check;
  EXPECT_EQ(check.revision(), -1);
  EXPECT_TRUE(check.Complete());  // no chunk: nothing announced
  ASSERT_TRUE(check.Accept(Chunk(0, 3, 5, {0.1, 0.2, 0.01, 0.3, 0.4, 0.01})));
  EXPECT_FALSE(check.Complete());
  ASSERT_TRUE(check.Accept(Chunk(2, 3, 5, {0.5, 0.6, 0.01})));
  EXPECT_TRUE(check.Complete());
  EXPECT_EQ(check.disks(), 3);
  EXPECT_EQ(check.revision(), 5);
}

TEST(PointsStreamCheckTest, AnEmptySessionIsOneEmptyChunk) {
  PointsStreamCheck check;
  ASSERT_TRUE(check.Accept(Chunk(0, 0, 1, {})));
  EXPECT_TRUE(check.Complete());
  EXPECT_EQ(check.disks(), 0);
}

TEST(PointsStreamCheckTest, RefusesAGapOrAnOverlap) {
  PointsStreamCheck gap;
  ASSERT_TRUE(gap.Accept(Chunk(0, 4, 1, {0, 0, 1})));
  EXPECT_FALSE(gap.Accept(Chunk(2, 4, 1, {0, 0, 1})));
  PointsStreamCheck overlap;
  ASSERT_TRUE(overlap.Accept(Chunk(0, 4, 1, {0, 0, 1, 1, 1, 1})));
  EXPECT_FALSE(overlap.Accept(Chunk(1, 4, 1, {0, 0, 1})));
  PointsStreamCheck late_start;
  EXPECT_FALSE(late_start.Accept(Chunk(1, 4, 1, {0, 0, 1})));
}

TEST(PointsStreamCheckTest, RefusesAnotherTotalOrRevision) {
  PointsStreamCheck total;
  ASSERT_TRUE(total.Accept(Chunk(0, 2, 1, {0, 0, 1})));
  EXPECT_FALSE(total.Accept(Chunk(1, 3, 1, {0, 0, 1})));
  PointsStreamCheck revision;
  ASSERT_TRUE(revision.Accept(Chunk(0, 2, 1, {0, 0, 1})));
  EXPECT_FALSE(revision.Accept(Chunk(1, 2, 2, {0, 0, 1})));
}

TEST(PointsStreamCheckTest, RefusesPartOfADisk) {
  PointsStreamCheck check;
  EXPECT_FALSE(check.Accept(Chunk(0, 1, 1, {0, 0})));
}

TEST(PointsStreamCheckTest, FewerDisksThanAnnouncedAreIncomplete) {
  PointsStreamCheck check;
  ASSERT_TRUE(check.Accept(Chunk(0, 5, 1, {0, 0, 1, 1, 1, 1})));
  EXPECT_FALSE(check.Complete());
  EXPECT_EQ(check.disks(), 2);
}

}  // namespace
}  // namespace disktune::cli

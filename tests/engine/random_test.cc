#include "server/engine/base/random.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

namespace disktune {
namespace {

// The reference outputs of splitmix64.c (Vigna) seeded with 0: the packings of every seed depend
// on these bits staying the same.
TEST(RandomTest, SplitMix64MatchesTheReference) {
  SplitMix64 stream(0);
  EXPECT_EQ(stream.Next(), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(stream.Next(), 0x6e789e6aa1b965f4ULL);
  EXPECT_EQ(stream.Next(), 0x06c45d188009454fULL);
  EXPECT_EQ(SplitMix64Hash(0), 0xe220a8397b1dcdafULL);
  // Stream k of a family is the (k + 1)-th output of the stream at the family's seed.
  SplitMix64 family(12345);
  for (uint64_t k = 0; k < 4; ++k) EXPECT_EQ(DeriveSeed(12345, k), family.Next());
}

TEST(RandomTest, Xoshiro256PlusPlusIsSeededBySplitMix64AndDeterministic) {
  Xoshiro256PlusPlus a(7), b(7), c(8);
  std::vector<uint64_t> first;
  for (int k = 0; k < 8; ++k) first.push_back(a.Next());
  for (int k = 0; k < 8; ++k) EXPECT_EQ(b.Next(), first[k]);
  EXPECT_NE(c.Next(), first[0]);
  // Index stays in range and reaches every value.
  std::vector<int> seen(5, 0);
  for (int k = 0; k < 1000; ++k) ++seen[a.Index(5)];
  for (const int s : seen) EXPECT_GT(s, 150);
}

TEST(RandomTest, TuningDistributionsStayInRange) {
  TuningRng rng(3);
  for (int k = 0; k < 1000; ++k) {
    const double u = UniformReal(rng, -2, 3);
    EXPECT_GE(u, -2);
    EXPECT_LT(u, 3);
    EXPECT_LT(UniformIndex(rng, 7), 7u);
  }
}

}  // namespace
}  // namespace disktune

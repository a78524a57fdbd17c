#include "server/engine/phases/change_counts.h"

#include <gtest/gtest.h>

namespace disktune {
namespace {

TEST(ChangeCountsTest, AttemptsAndSumsAddUp) {
  ChangeCounts counts;
  counts += PhaseAttempt{true, 2, 0, 1};
  counts += PhaseAttempt{};  // an attempt that changed nothing
  counts += PhaseAttempt{true, 0, 1, 3};
  EXPECT_EQ(counts.attempts, 3);
  EXPECT_EQ(counts.applied, 2);
  EXPECT_EQ(counts.injected, 2);
  EXPECT_EQ(counts.ejected, 1);
  EXPECT_EQ(counts.moved, 4);
  EXPECT_EQ(counts.changes(), 7);
  ChangeCounts total;
  total += counts;
  total += counts;
  EXPECT_EQ(total.attempts, 6);
  EXPECT_EQ(total.applied, 4);
  EXPECT_EQ(total.changes(), 14);
}

}  // namespace
}  // namespace disktune

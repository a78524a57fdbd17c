#include "server/engine/base/run_parts.h"

#include <gtest/gtest.h>

#include <atomic>
#include <new>
#include <stdexcept>
#include <thread>
#include <vector>

namespace disktune {
namespace {

TEST(RunPartsTest, RunsEveryPartOnceWithPartZeroOnTheCaller) {
  std::vector<std::atomic<int>> runs(5);
  std::thread::id zero;
  RunParts(5, [&](size_t part) {
    ++runs[part];
    if (part == 0) zero = std::this_thread::get_id();
  });
  for (const auto& r : runs) EXPECT_EQ(r.load(), 1);
  EXPECT_EQ(zero, std::this_thread::get_id());
  RunParts(0, [](size_t) { FAIL() << "no part to run"; });
}

// A worker's std::bad_alloc must reach the caller (a std::thread would std::terminate), after
// every other part has finished.
TEST(RunPartsTest, AnExceptionInAWorkerReachesTheCallerAfterTheJoin) {
  std::atomic<int> finished{0};
  EXPECT_THROW(RunParts(4,
                        [&](size_t part) {
                          if (part == 2) throw std::bad_alloc();
                          if (part == 3) throw std::runtime_error("later part");
                          ++finished;
                        }),
               std::bad_alloc);
  EXPECT_EQ(finished.load(), 2);
  EXPECT_THROW(RunParts(2,
                        [](size_t part) {
                          if (part == 0) throw std::runtime_error("on the caller");
                        }),
               std::runtime_error);
}

}  // namespace
}  // namespace disktune

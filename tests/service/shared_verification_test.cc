#include "server/service/shared_verification.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

namespace disktune {
namespace {

using std::chrono::milliseconds;

CachedStats StatsOf(int64_t revision, int64_t disks) {
  CachedStats stats;
  stats.revision = revision;
  stats.stats.disk_count = disks;
  return stats;
}

absl::Status NeverStop() { return absl::OkStatus(); }

TEST(SharedVerificationTest, CacheIsKeyedByRevision) {
  SharedVerification verification;
  EXPECT_FALSE(verification.Cached(1).has_value());
  verification.Put(StatsOf(1, 7));
  ASSERT_TRUE(verification.Cached(1).has_value());
  EXPECT_EQ(verification.Cached(1)->stats.disk_count, 7);
  EXPECT_FALSE(verification.Cached(2).has_value());
  verification.Put(StatsOf(0, 5));  // older: ignored
  EXPECT_EQ(verification.Cached(1)->stats.disk_count, 7);
}

TEST(SharedVerificationTest, CachedFiguresOfTheRevisionOrLaterAreNotVerifiedAgain) {
  SharedVerification verification;
  verification.Put(StatsOf(3, 9));
  std::atomic<int> calls{0};
  const auto verify = [&]() -> absl::StatusOr<CachedStats> {
    ++calls;
    return StatsOf(4, 10);
  };
  auto at2 = verification.AtLeast(2, verify, NeverStop);
  ASSERT_TRUE(at2.ok());
  EXPECT_EQ(at2->revision, 3);
  EXPECT_EQ(calls.load(), 0);
  auto at4 = verification.AtLeast(4, verify, NeverStop);
  ASSERT_TRUE(at4.ok());
  EXPECT_EQ(at4->revision, 4);
  EXPECT_EQ(calls.load(), 1);
}

// Eight readers of one revision: one verification, eight answers.
TEST(SharedVerificationTest, ConcurrentReadersOfARevisionShareOneVerification) {
  SharedVerification verification;
  std::atomic<int> calls{0}, concurrent{0}, most_concurrent{0};
  const auto verify = [&]() -> absl::StatusOr<CachedStats> {
    const int now = ++concurrent;
    most_concurrent = std::max(most_concurrent.load(), now);
    ++calls;
    std::this_thread::sleep_for(milliseconds(200));
    --concurrent;
    return StatsOf(5, 42);
  };
  std::vector<absl::StatusOr<CachedStats>> results(8, absl::UnknownError("not run"));
  {
    std::vector<std::jthread> readers;
    for (int i = 0; i < 8; ++i) {
      readers.emplace_back([&, i] { results[i] = verification.AtLeast(5, verify, NeverStop); });
    }
  }
  EXPECT_EQ(calls.load(), 1);
  EXPECT_EQ(verification.runs(), 1);
  for (const auto& r : results) {
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_EQ(r->revision, 5);
    EXPECT_EQ(r->stats.disk_count, 42);
  }
}

// Readers of successive revisions (as during a Tune): verifications never overlap, and each
// reader gets figures of its revision or a later one.
TEST(SharedVerificationTest, VerificationsOfASessionNeverOverlap) {
  SharedVerification verification;
  std::atomic<int64_t> current{1};
  std::atomic<int> concurrent{0}, most_concurrent{0};
  const auto verify = [&]() -> absl::StatusOr<CachedStats> {
    const int now = ++concurrent;
    most_concurrent = std::max(most_concurrent.load(), now);
    const int64_t revision = current.load();
    std::this_thread::sleep_for(milliseconds(20));
    --concurrent;
    return StatsOf(revision, revision);
  };
  {
    std::vector<std::jthread> readers;
    for (int i = 0; i < 8; ++i) {
      readers.emplace_back([&] {
        for (int k = 0; k < 10; ++k) {
          const int64_t wanted = current.load();
          auto r = verification.AtLeast(wanted, verify, NeverStop);
          ASSERT_TRUE(r.ok());
          EXPECT_GE(r->revision, wanted);
        }
      });
    }
    std::jthread writer([&] {
      for (int k = 0; k < 20; ++k) {
        std::this_thread::sleep_for(milliseconds(5));
        ++current;
      }
    });
  }
  EXPECT_EQ(most_concurrent.load(), 1);
  // Far fewer than the 80 reads.
  EXPECT_LT(verification.runs(), 40);
}

// A failed verification (say its caller was cancelled) is not handed to the others: one of them
// verifies again.
TEST(SharedVerificationTest, AFailedVerificationIsRetriedByAWaiter) {
  SharedVerification verification;
  std::atomic<int> calls{0};
  const auto verify = [&]() -> absl::StatusOr<CachedStats> {
    const int call = ++calls;
    std::this_thread::sleep_for(milliseconds(100));
    if (call == 1) return absl::CancelledError("the call was cancelled");
    return StatsOf(2, 3);
  };
  absl::StatusOr<CachedStats> first = absl::UnknownError(""), second = absl::UnknownError("");
  {
    std::jthread a([&] { first = verification.AtLeast(2, verify, NeverStop); });
    std::this_thread::sleep_for(milliseconds(30));
    std::jthread b([&] { second = verification.AtLeast(2, verify, NeverStop); });
  }
  EXPECT_EQ(first.status().code(), absl::StatusCode::kCancelled);
  ASSERT_TRUE(second.ok()) << second.status();
  EXPECT_EQ(second->revision, 2);
  EXPECT_EQ(calls.load(), 2);
}

TEST(SharedVerificationTest, AWaiterWhoseCallEndsStopsWaiting) {
  SharedVerification verification;
  std::atomic<bool> release{false};
  const auto slow = [&]() -> absl::StatusOr<CachedStats> {
    while (!release) std::this_thread::sleep_for(milliseconds(5));
    return StatsOf(1, 1);
  };
  std::jthread verifier([&] { (void)verification.AtLeast(1, slow, NeverStop); });
  std::this_thread::sleep_for(milliseconds(30));
  const auto start = std::chrono::steady_clock::now();
  const auto waited = verification.AtLeast(
      1, slow, [] { return absl::DeadlineExceededError("the deadline passed"); });
  EXPECT_EQ(waited.status().code(), absl::StatusCode::kDeadlineExceeded);
  EXPECT_LT(std::chrono::steady_clock::now() - start, milliseconds(500));
  release = true;
}

}  // namespace
}  // namespace disktune

namespace disktune {
namespace {

// While a Tune runs (yield), readers' verifications take at most half the time: the next starts
// no sooner than the last one took after it ended.
TEST(SharedVerificationTest, ReadersYieldingToATuneLeaveGapsAsLongAsTheVerifications) {
  SharedVerification verification;
  const auto verify_at = [](int64_t revision) {
    return [revision]() -> absl::StatusOr<CachedStats> {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      CachedStats stats;
      stats.revision = revision;
      return stats;
    };
  };
  const auto never_stop = [] { return absl::OkStatus(); };
  ASSERT_TRUE(verification.AtLeast(1, verify_at(1), never_stop, /*yield=*/true).ok());
  auto start = std::chrono::steady_clock::now();
  ASSERT_TRUE(verification.AtLeast(2, verify_at(2), never_stop, /*yield=*/true).ok());
  // 100 ms of gap, then 100 ms of verification.
  EXPECT_GE(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(190));
  start = std::chrono::steady_clock::now();
  ASSERT_TRUE(verification.AtLeast(3, verify_at(3), never_stop, /*yield=*/false).ok());
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(180));
}

}  // namespace
}  // namespace disktune

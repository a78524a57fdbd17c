#include "server/service/session_mutex.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <shared_mutex>
#include <thread>

namespace disktune {
namespace {

TEST(SessionMutexTest, ReadersShareAndExcludeTheWriter) {
  SessionMutex mu;
  std::shared_lock<SessionMutex> a(mu);
  EXPECT_TRUE(mu.try_lock_shared());
  mu.unlock_shared();
  EXPECT_FALSE(mu.try_lock());
  a.unlock();
  EXPECT_TRUE(mu.try_lock());
  EXPECT_FALSE(mu.try_lock_shared());
  mu.unlock();
}

// A writer waiting for a reader keeps new readers out, so back-to-back readers cannot starve it.
TEST(SessionMutexTest, AWaitingWriterKeepsNewReadersOut) {
  SessionMutex mu;
  std::shared_lock<SessionMutex> reader(mu);
  std::atomic<bool> written{false};
  std::jthread writer([&] {
    const std::unique_lock<SessionMutex> lock(mu);
    written = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // the writer is waiting now
  EXPECT_FALSE(written.load());
  EXPECT_FALSE(mu.try_lock_shared()) << "a new reader entered past a waiting writer";
  reader.unlock();
  writer.join();
  EXPECT_TRUE(written.load());
  EXPECT_TRUE(mu.try_lock_shared());
  mu.unlock_shared();
}

}  // namespace
}  // namespace disktune

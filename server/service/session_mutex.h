// A session's reader/writer lock, preferring writers. std::shared_mutex (a glibc rwlock that
// prefers readers) let back-to-back readers hold a session's lock without a gap, so a Tune
// waiting to write one slice back waited for all of them: eight StreamPoints readers made a Tune
// of 10^6 disks 2.5 times slower. Here a waiting writer stops new readers from entering.
// Readers must not take the lock twice on one thread (a writer waiting between would deadlock).
#ifndef DISKTUNE_SERVER_SERVICE_SESSION_MUTEX_H_
#define DISKTUNE_SERVER_SERVICE_SESSION_MUTEX_H_

#include <pthread.h>

namespace disktune {

// Meets the standard SharedMutex requirements: use it with std::shared_lock and std::unique_lock.
class SessionMutex {
 public:
  SessionMutex();
  SessionMutex(const SessionMutex&) = delete;
  SessionMutex& operator=(const SessionMutex&) = delete;
  ~SessionMutex();

  void lock();
  bool try_lock();
  void unlock();
  void lock_shared();
  bool try_lock_shared();
  void unlock_shared();

 private:
  pthread_rwlock_t rwlock_;
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_SESSION_MUTEX_H_

#include "server/service/session_mutex.h"

namespace disktune {

SessionMutex::SessionMutex() {
  pthread_rwlockattr_t attr;
  pthread_rwlockattr_init(&attr);
  // glibc's writer preference; the "nonrecursive" kind is the one that honours it.
  pthread_rwlockattr_setkind_np(&attr, PTHREAD_RWLOCK_PREFER_WRITER_NONRECURSIVE_NP);
  pthread_rwlock_init(&rwlock_, &attr);
  pthread_rwlockattr_destroy(&attr);
}

SessionMutex::~SessionMutex() { pthread_rwlock_destroy(&rwlock_); }

void SessionMutex::lock() { pthread_rwlock_wrlock(&rwlock_); }
bool SessionMutex::try_lock() { return pthread_rwlock_trywrlock(&rwlock_) == 0; }
void SessionMutex::unlock() { pthread_rwlock_unlock(&rwlock_); }
void SessionMutex::lock_shared() { pthread_rwlock_rdlock(&rwlock_); }
bool SessionMutex::try_lock_shared() { return pthread_rwlock_tryrdlock(&rwlock_) == 0; }
void SessionMutex::unlock_shared() { pthread_rwlock_unlock(&rwlock_); }

}  // namespace disktune

// Ctrl-C during `disktune tune`: waits for SIGINT on its own thread (the signal is blocked
// everywhere else) and cancels the call with ClientContext::TryCancel, which is not
// async-signal-safe and so cannot run in a handler. A second SIGINT exits at once.
#ifndef DISKTUNE_CLIENT_INTERRUPT_WATCHER_H_
#define DISKTUNE_CLIENT_INTERRUPT_WATCHER_H_

#include <atomic>
#include <thread>

#include "grpcpp/grpcpp.h"

namespace disktune::cli {

class InterruptWatcher {
 public:
  // SIGINT must already be blocked in every thread (BlockInterrupts, before any thread exists).
  explicit InterruptWatcher(grpc::ClientContext* context);
  InterruptWatcher(const InterruptWatcher&) = delete;
  InterruptWatcher& operator=(const InterruptWatcher&) = delete;
  ~InterruptWatcher();

  bool interrupted() const { return interrupted_.load(); }

  // Blocks SIGINT in the calling thread and so in every thread it starts afterwards.
  static void BlockInterrupts();

 private:
  void Run();

  grpc::ClientContext* const context_;
  std::atomic<bool> done_{false};
  std::atomic<bool> interrupted_{false};
  std::thread thread_;  // last: starts after everything it uses
};

}  // namespace disktune::cli

#endif  // DISKTUNE_CLIENT_INTERRUPT_WATCHER_H_

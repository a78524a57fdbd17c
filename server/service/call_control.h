// A call's deadline, cancellation and the server's stop signal, as the engine's RunControl.
#ifndef DISKTUNE_SERVER_SERVICE_CALL_CONTROL_H_
#define DISKTUNE_SERVER_SERVICE_CALL_CONTROL_H_

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "absl/status/status.h"
#include "grpcpp/grpcpp.h"
#include "server/engine/base/run_control.h"

namespace disktune {

using SteadyClock = std::chrono::steady_clock;

// The call's deadline on the engine's clock (the engine compares against steady_clock).
SteadyClock::time_point SteadyDeadline(const grpc::ServerContext& context);

double SecondsSince(SteadyClock::time_point start);

// The engine polls an atomic flag; gRPC's sync API exposes cancellation only as
// ServerContext::IsCancelled(). A watcher thread copies one into the other while the engine
// works, so even engine loops that never report progress stop promptly. `aborting` (the
// server's second stop signal) stops the work the same way.
class CallControl {
 public:
  CallControl(grpc::ServerContext* context, const std::atomic<bool>* aborting);
  CallControl(const CallControl&) = delete;
  CallControl& operator=(const CallControl&) = delete;
  ~CallControl();

  const RunControl& control() const { return control_; }
  bool aborting() const { return aborting_->load(std::memory_order_relaxed); }

  // The engine's CANCELLED, told apart when the server, not the caller, stopped the call.
  absl::Status Explain(const absl::Status& status) const;

 private:
  void Poll();
  void Watch();

  grpc::ServerContext* const context_;
  const std::atomic<bool>* const aborting_;
  std::atomic<bool> cancelled_{false};
  const RunControl control_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool done_ = false;    // guarded by mu_
  std::thread watcher_;  // last: starts after everything it uses
};

}  // namespace disktune

#endif  // DISKTUNE_SERVER_SERVICE_CALL_CONTROL_H_

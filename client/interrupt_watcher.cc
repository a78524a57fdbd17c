#include "client/interrupt_watcher.h"

#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>

#include "client/connection.h"

namespace disktune::cli {

InterruptWatcher::InterruptWatcher(grpc::ClientContext* context)
    : context_(context), thread_([this] { Run(); }) {}

InterruptWatcher::~InterruptWatcher() {
  done_.store(true);
  thread_.join();
}

void InterruptWatcher::BlockInterrupts() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

void InterruptWatcher::Run() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  const timespec poll{0, 50'000'000};
  while (!done_.load()) {
    if (sigtimedwait(&set, nullptr, &poll) != SIGINT) continue;
    if (interrupted_.exchange(true)) std::_Exit(kExitInterrupted);
    if (isatty(STDERR_FILENO)) std::fputs("\r\033[K", stderr);
    std::fputs("interrupt: cancelling the tune (Ctrl-C again to quit at once)\n", stderr);
    context_->TryCancel();
  }
}

}  // namespace disktune::cli

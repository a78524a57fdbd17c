#include "client/spinner.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <utility>

namespace disktune::cli {

Spinner::Spinner(std::string what) : what_(std::move(what)) {
  if (!isatty(STDERR_FILENO)) return;
  thread_ = std::thread([this] { Run(); });
}

Spinner::~Spinner() {
  if (!thread_.joinable()) return;
  {
    const std::lock_guard<std::mutex> lock(mu_);
    done_ = true;
  }
  cv_.notify_one();
  thread_.join();
  std::fputs("\r\033[K", stderr);  // erase the line
  std::fflush(stderr);
}

void Spinner::Run() {
  static constexpr char kFrames[] = "|/-\\";
  const auto start = std::chrono::steady_clock::now();
  std::unique_lock<std::mutex> lock(mu_);
  for (int frame = 0; !cv_.wait_for(lock, std::chrono::milliseconds(100), [this] { return done_; });
       ++frame) {
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (elapsed < 0.5) continue;  // quick calls never flash a line
    std::fprintf(stderr, "\r%c %s %.1f s", kFrames[frame % 4], what_.c_str(), elapsed);
    std::fflush(stderr);
  }
}

}  // namespace disktune::cli

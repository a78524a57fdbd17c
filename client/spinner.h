// While a long call runs, shows "<what> 3.2 s" on stderr, redrawn in place; only when stderr is a
// terminal, so scripts and logs never see it.
#ifndef DISKTUNE_CLIENT_SPINNER_H_
#define DISKTUNE_CLIENT_SPINNER_H_

#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

namespace disktune::cli {

class Spinner {
 public:
  explicit Spinner(std::string what);
  Spinner(const Spinner&) = delete;
  Spinner& operator=(const Spinner&) = delete;
  // Stops the drawing and erases the line.
  ~Spinner();

 private:
  void Run();

  const std::string what_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool done_ = false;  // guarded by mu_
  std::thread thread_;
};

}  // namespace disktune::cli

#endif  // DISKTUNE_CLIENT_SPINNER_H_

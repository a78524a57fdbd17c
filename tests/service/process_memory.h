// The test process's memory as the kernel counts it (/proc/self/status), for the memory budget
// tests: the server runs in this process, so its peak RSS is the process's.
#ifndef DISKTUNE_TESTS_SERVICE_PROCESS_MEMORY_H_
#define DISKTUNE_TESTS_SERVICE_PROCESS_MEMORY_H_

#include <malloc.h>

#include <cstdint>
#include <fstream>
#include <string>

namespace disktune {

// A field of /proc/self/status in bytes ("VmRSS", "VmHWM"); -1 when absent.
inline int64_t ProcStatusBytes(const std::string& field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(field + ":", 0) == 0) return std::stoll(line.substr(field.size() + 1)) * 1024;
  }
  return -1;
}

// Resets VmHWM to the current RSS (Linux >= 4.0: "5" to clear_refs); false when not allowed.
inline bool ResetPeakRss() {
  std::ofstream out("/proc/self/clear_refs");
  out << "5";
  out.flush();
  return out.good();
}

// Measures the growth of peak RSS over `work`, from a trimmed heap (freed memory that glibc kept
// mapped would otherwise hide allocations). -1 when the peak cannot be reset.
template <typename F>
int64_t PeakRssGrowth(F&& work) {
  malloc_trim(0);
  if (!ResetPeakRss()) return -1;
  const int64_t before = ProcStatusBytes("VmRSS");
  work();
  return ProcStatusBytes("VmHWM") - before;
}

}  // namespace disktune

#endif  // DISKTUNE_TESTS_SERVICE_PROCESS_MEMORY_H_

#include "server/engine/base/run_parts.h"

#include <exception>
#include <thread>
#include <vector>

namespace disktune {

void RunParts(size_t parts, absl::FunctionRef<void(size_t)> body) {
  std::vector<std::exception_ptr> errors(parts);
  const auto guarded = [&](size_t part) {
    try {
      body(part);
    } catch (...) {
      errors[part] = std::current_exception();
    }
  };
  {
    std::vector<std::jthread> helpers;
    try {
      helpers.reserve(parts > 0 ? parts - 1 : 0);
      for (size_t part = 1; part < parts; ++part) helpers.emplace_back(guarded, part);
    } catch (...) {
      // No thread (or no memory for one): the parts not started run here, in order.
      for (size_t part = helpers.size() + 1; part < parts; ++part) guarded(part);
    }
    if (parts > 0) guarded(0);
  }
  for (const std::exception_ptr& error : errors) {
    if (error) std::rethrow_exception(error);
  }
}

}  // namespace disktune

// Fork-join over a few threads without letting an exception end the process: a std::thread whose
// function throws calls std::terminate, so a std::bad_alloc in a sampler's or tuner's helper
// thread would take the whole server down with every session in it.
#ifndef DISKTUNE_SERVER_ENGINE_BASE_RUN_PARTS_H_
#define DISKTUNE_SERVER_ENGINE_BASE_RUN_PARTS_H_

#include <cstddef>

#include "absl/functional/function_ref.h"

namespace disktune {

// Runs body(part) for every part in [0, parts): part 0 on the calling thread, the others on
// threads of their own, and joins them all. When parts throw, the exception of the lowest such
// part is rethrown on the calling thread after every thread has joined.
void RunParts(size_t parts, absl::FunctionRef<void(size_t)> body);

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_BASE_RUN_PARTS_H_

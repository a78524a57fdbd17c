#include "server/service/handler_guard.h"

#include <exception>
#include <new>
#include <stdexcept>

#include "absl/strings/str_cat.h"

namespace disktune {

absl::Status Guarded(absl::FunctionRef<absl::Status()> body) noexcept {
  try {
    return body();
  } catch (const std::bad_alloc&) {
    return absl::ResourceExhaustedError(
        "the server ran out of memory for this call; nothing else was affected: retry later, or "
        "ask for less (a larger radius, a smaller domain or frequency); lower --max-memory-bytes "
        "if this recurs");
  } catch (const std::length_error& e) {
    return absl::ResourceExhaustedError(
        absl::StrCat("the call asked for more than the server can hold (", e.what(), ")"));
  } catch (const std::exception& e) {
    return absl::InternalError(
        absl::StrCat("the server failed on this call: ", e.what(), "; please report it"));
  } catch (...) {
    return absl::InternalError("the server failed on this call; please report it");
  }
}

}  // namespace disktune

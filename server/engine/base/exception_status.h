// The one place where the engine turns exceptions from the libraries it calls (CGAL, the standard
// library) into statuses, so that none escapes to a caller that expects a status.
#ifndef DISKTUNE_SERVER_ENGINE_BASE_EXCEPTION_STATUS_H_
#define DISKTUNE_SERVER_ENGINE_BASE_EXCEPTION_STATUS_H_

#include <exception>
#include <new>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"

namespace disktune {

// Runs `work` (which returns a status or StatusOr) for `activity` ("triangulating the packing").
// std::bad_alloc becomes RESOURCE_EXHAUSTED, with `advice` ("mesh a smaller packing"); any other
// exception INTERNAL, with its what().
template <typename Work>
auto StatusOfThrowing(absl::string_view activity, absl::string_view advice, Work&& work)
    -> decltype(work()) {
  try {
    return work();
  } catch (const std::bad_alloc&) {
    return absl::ResourceExhaustedError(
        absl::StrCat("out of memory while ", activity, "; ", advice));
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("CGAL failed while ", activity, ": ", e.what()));
  }
}

}  // namespace disktune

#endif  // DISKTUNE_SERVER_ENGINE_BASE_EXCEPTION_STATUS_H_

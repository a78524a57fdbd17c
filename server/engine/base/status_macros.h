// The two status macros Abseil 20220623 lacks, under their upstream names.
#ifndef DISKTUNE_SERVER_ENGINE_BASE_STATUS_MACROS_H_
#define DISKTUNE_SERVER_ENGINE_BASE_STATUS_MACROS_H_

#include "absl/status/status.h"
#include "absl/status/statusor.h"

#define DT_STATUS_CONCAT_INNER_(a, b) a##b
#define DT_STATUS_CONCAT_(a, b) DT_STATUS_CONCAT_INNER_(a, b)

// Returns from the enclosing function when `expr` is not OK.
#define RETURN_IF_ERROR(expr)                                                  \
  do {                                                                         \
    if (absl::Status dt_status_ = (expr); !dt_status_.ok()) return dt_status_; \
  } while (0)

// `ASSIGN_OR_RETURN(auto x, MakeX());` declares x from an OK StatusOr or returns its status.
#define ASSIGN_OR_RETURN(lhs, rexpr) \
  DT_ASSIGN_OR_RETURN_IMPL_(DT_STATUS_CONCAT_(dt_statusor_, __LINE__), lhs, rexpr)
#define DT_ASSIGN_OR_RETURN_IMPL_(statusor, lhs, rexpr)    \
  auto statusor = (rexpr);                                 \
  if (!statusor.ok()) return std::move(statusor).status(); \
  lhs = *std::move(statusor)

#endif  // DISKTUNE_SERVER_ENGINE_BASE_STATUS_MACROS_H_

// How the commands print: "label:   value" lines, the verified figures every read shows, JSON in
// protobuf's mapping (--json), and files written whole.
#ifndef DISKTUNE_CLIENT_OUTPUT_H_
#define DISKTUNE_CLIENT_OUTPUT_H_

#include <functional>
#include <ostream>
#include <string>

#include "disktune/v1/packing_service.pb.h"
#include "google/protobuf/message.h"

namespace disktune::cli {

// printf into a string (up to 511 characters: one line of figures).
std::string Format(const char* format, ...) __attribute__((format(printf, 1, 2)));

// One "label:   value" line on stdout, labels padded so that the values line up.
void PrintField(const char* label, const std::string& value);

// The verified figures (`stats`, `get`, and the end of `tune`).
void PrintStats(const disktune::v1::PackingStats& stats);

// "torus, side 1" or "polygon (N bytes of WKT)" (`get` and `list`).
std::string DomainSummary(const disktune::v1::Domain& domain);

// Proto field names, zero and false fields printed too, ending in a newline.
std::string ToJson(const google::protobuf::Message& message);

// Opens `path`, lets `write` fill it, closes it; UsageError when it cannot be opened or written.
void WriteFile(const std::string& path, const std::function<void(std::ostream&)>& write);

}  // namespace disktune::cli

#endif  // DISKTUNE_CLIENT_OUTPUT_H_

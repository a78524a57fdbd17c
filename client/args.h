// Reading what the user typed after CLI11 has parsed it: numbers given as text (so that the
// server, not the client, judges nan and inf) and files named on the command line. Mistakes
// throw UsageError (exit 2).
#ifndef DISKTUNE_CLIENT_ARGS_H_
#define DISKTUNE_CLIENT_ARGS_H_

#include <string>
#include <vector>

namespace disktune::cli {

// What strtod accepts, nan and inf included; `what` names the flag in the message.
double ParseDouble(const std::string& text, const std::string& what);

// Comma-separated ParseDouble values.
std::vector<double> ParseDoubleList(const std::string& text, const std::string& what);

// The whole file, bytes as they are.
std::string ReadFile(const std::string& path);

// True when `text` is well-formed UTF-8 (proto3 strings must be: gRPC refuses others with a bare
// INTERNAL).
bool IsUtf8(const std::string& text);

}  // namespace disktune::cli

#endif  // DISKTUNE_CLIENT_ARGS_H_

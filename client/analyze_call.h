// The Analyze call shared by `analyze` (figures and CSV) and `render` (plots and the spectrum
// image): its flags and the call under a spinner.
#ifndef DISKTUNE_CLIENT_ANALYZE_CALL_H_
#define DISKTUNE_CLIENT_ANALYZE_CALL_H_

#include <string>

#include "CLI/CLI.hpp"
#include "client/connection.h"
#include "disktune/v1/packing_service.pb.h"
#include "grpcpp/grpcpp.h"

namespace disktune::cli {

// `analyze` and `render` may run half a minute on 10^5 disks (the server's periodogram budget),
// longer on a loaded machine: their deadline unless --timeout is given.
inline constexpr double kDefaultAnalyzeTimeoutSeconds = 300;

// What Analyze is asked for.
struct AnalyzeOptions {
  int max_frequency = 0;
  int rdf_bins = 0;
  double rdf_max_distance = 0;
  bool include_spectrum_image = false;
  bool include_fibre_descriptors = false;
};

// --max-frequency, --rdf-bins and --rdf-max, into `options`.
void AddAnalyzeOptions(CLI::App* subcommand, AnalyzeOptions* options);

grpc::Status CallAnalyze(Client& client, const std::string& name, const AnalyzeOptions& options,
                         disktune::v1::Analysis* analysis);

}  // namespace disktune::cli

#endif  // DISKTUNE_CLIENT_ANALYZE_CALL_H_

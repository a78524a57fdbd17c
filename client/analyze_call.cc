#include "client/analyze_call.h"

#include "client/spinner.h"

namespace disktune::cli {

void AddAnalyzeOptions(CLI::App* subcommand, AnalyzeOptions* options) {
  subcommand
      ->add_option("--max-frequency", options->max_frequency,
                   "largest integer frequency of the periodogram (0: ceil(2.5 sqrt(N)), shrunk "
                   "to the server's work budget)")
      ->check(CLI::NonNegativeNumber);
  subcommand->add_option("--rdf-bins", options->rdf_bins, "bins of g(r) (0: 100; at most 100000)")
      ->check(CLI::Range(0, 100000));
  subcommand
      ->add_option("--rdf-max", options->rdf_max_distance,
                   "largest distance of g(r) in units of d_hex = sqrt(2 A / (sqrt(3) N)) "
                   "(0: 4, lowered to half a small torus)")
      ->check(CLI::NonNegativeNumber);
}

grpc::Status CallAnalyze(Client& client, const std::string& name, const AnalyzeOptions& options,
                         disktune::v1::Analysis* analysis) {
  disktune::v1::AnalyzeRequest request;
  request.set_name(name);
  request.set_max_frequency(options.max_frequency);
  request.set_rdf_bins(options.rdf_bins);
  request.set_rdf_max_distance(options.rdf_max_distance);
  request.set_include_spectrum_image(options.include_spectrum_image);
  request.set_include_fibre_descriptors(options.include_fibre_descriptors);
  const Spinner spinner("analysing");
  return client.Call(&disktune::v1::PackingService::Stub::Analyze, request, analysis);
}

}  // namespace disktune::cli

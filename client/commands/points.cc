// `disktune points NAME --out FILE|-`: the session's disks as CSV x,y,radius with 17 significant
// digits, streamed to the file as the chunks arrive.
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "client/commands/commands.h"
#include "client/csv_writer.h"
#include "client/points_stream.h"
#include "client/spinner.h"

namespace disktune::cli {
namespace {

namespace v1 = disktune::v1;

// The --out file, or stdout for "-"; closed (a file) or flushed (stdout) once.
class OutputFile {
 public:
  explicit OutputFile(const std::string& path)
      : is_stdout_(path == "-"), file_(is_stdout_ ? stdout : std::fopen(path.c_str(), "wb")) {
    if (file_ == nullptr) throw UsageError{"cannot write the file \"" + path + "\""};
  }
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  ~OutputFile() { Close(); }

  std::FILE* get() const { return file_; }
  bool is_stdout() const { return is_stdout_; }

  // False when the last bytes could not be written.
  bool Close() {
    if (file_ == nullptr) return true;
    const bool ok = is_stdout_ ? std::fflush(file_) == 0 : std::fclose(file_) == 0;
    file_ = nullptr;
    return ok;
  }

 private:
  const bool is_stdout_;
  std::FILE* file_;
};

class PointsCommand final : public Command {
 public:
  explicit PointsCommand(CLI::App* app)
      : Command(app->add_subcommand(
            "points", "write a session's disks as CSV x,y,radius (x,y,z,radius on surfaces)")) {
    AddNameArgument(subcommand(), &name_);
    subcommand()->add_option("--out", out_path_, "CSV file, or - for stdout")->required();
  }

  int Run(Client& client, const GlobalOptions&) override {
    OutputFile out(out_path_);
    // The header waits for the first chunk: surface sessions' chunks carry z as well.
    std::optional<CsvWriter> csv;
    bool written = true;
    int64_t disks = 0;
    grpc::Status status;
    std::vector<double> rows;
    {
      // Not with --out -: the spinner would land among the CSV lines on a terminal.
      const std::optional<Spinner> spinner =
          out.is_stdout() ? std::nullopt : std::make_optional<Spinner>("streaming points");
      status = StreamPoints(client, SessionName(name_), [&](const v1::PointsChunk& chunk) {
        const bool surface = chunk.z_size() > 0;
        if (!csv) csv.emplace(surface ? "x,y,z,radius" : "x,y,radius");
        const int n = chunk.xyr_size() / 3;
        if (surface) {
          rows.clear();
          for (int i = 0; i < n; ++i) {
            rows.insert(rows.end(),
                        {chunk.xyr(3 * i), chunk.xyr(3 * i + 1), chunk.z(i), chunk.xyr(3 * i + 2)});
          }
          csv->AppendRows(rows, 4);
        } else {
          csv->AppendRows(std::span<const double>(chunk.xyr().data(), chunk.xyr_size()), 3);
        }
        written = csv->FlushTo(out.get()) && written;
        disks += n;
      });
    }
    if (!csv) {
      csv.emplace("x,y,radius");
      written = csv->FlushTo(out.get()) && written;
    }
    written = out.Close() && written;
    if (!status.ok()) return client.Fail(status);
    if (!written) throw UsageError{"writing \"" + out_path_ + "\" failed"};
    if (!out.is_stdout()) std::cerr << "wrote " << disks << " disks to " << out_path_ << "\n";
    return 0;
  }

 private:
  std::string name_;
  std::string out_path_;
};

}  // namespace

std::unique_ptr<Command> AddPointsCommand(CLI::App* app) {
  return std::make_unique<PointsCommand>(app);
}

}  // namespace disktune::cli

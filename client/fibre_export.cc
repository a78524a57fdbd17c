#include "client/fibre_export.h"

#include <cstdio>
#include <fstream>
#include <sstream>

#include "absl/status/status.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/abaqus_inp.h"
#include "client/csv_writer.h"
#include "client/gmsh_mesh.h"

namespace disktune {
namespace {

absl::Status WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) return absl::InternalError(absl::StrCat("could not write ", path));
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<FibreExport> ExportFibreRve(const std::vector<double>& xy, double side,
                                           double fibre_radius, double min_gap,
                                           const std::string& path,
                                           const FibreRveOptions& options) {
  const size_t dot = path.rfind('.');
  const std::string stem = dot == std::string::npos ? path : path.substr(0, dot);
  std::string extension = dot == std::string::npos ? "" : path.substr(dot);
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  FibreExport out;
  if (extension == ".csv") {
    CsvWriter csv("x,y,fibre_radius");
    std::vector<double> rows;
    rows.reserve(xy.size() / 2 * 3);
    for (size_t i = 0; i + 1 < xy.size(); i += 2) {
      rows.insert(rows.end(), {xy[i], xy[i + 1], fibre_radius});
    }
    csv.AppendRows(rows, 3);
    if (absl::Status s = WriteText(path, csv.text()); !s.ok()) return s;
    out.files.push_back(path);
    return out;
  }
  if (extension != ".geo" && extension != ".msh" && extension != ".inp") {
    return absl::InvalidArgumentError(
        absl::StrCat("the export file must end in .csv, .geo, .msh or .inp, got \"", path, "\""));
  }
  const bool mesh = extension != ".geo";
  if (mesh && !(min_gap > 0)) {
    return absl::FailedPreconditionError(
        "a mesh needs a gap between fibres (touching fibres leave the matrix no width there); "
        "create the session with --min-gap > 0 (e.g. 0.05 R), or export the .geo");
  }
  absl::StatusOr<FibreRve> rve = BuildFibreRve(xy, side, fibre_radius, options);
  if (!rve.ok()) return rve.status();
  out.rve = *std::move(rve);
  const std::string geo = stem + ".geo";
  if (absl::Status s = WriteText(geo, out.rve.geo); !s.ok()) return s;
  out.files.push_back(geo);
  if (!mesh) return out;
  const std::string msh = stem + ".msh";
  if (absl::Status s = RunGmsh(geo, msh, stem + ".gmsh.log"); !s.ok()) return s;
  out.files.push_back(msh);
  if (extension == ".msh") return out;
  std::ifstream in(msh, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  absl::StatusOr<GmshMesh> read = ReadGmshMsh41(text.str());
  if (!read.ok()) return read.status();
  absl::StatusOr<std::string> inp = WriteAbaqusInp(
      *read, out.rve, side,
      absl::StrFormat("disktune fibre RVE: %d fibres of radius %.17g, min gap %.17g, side %.17g "
                      "(periodic); %s",
                      out.rve.fibre_count, fibre_radius, min_gap, side, options.title));
  if (!inp.ok()) return inp.status();
  if (absl::Status s = WriteText(path, *inp); !s.ok()) return s;
  out.files.push_back(path);
  return out;
}

}  // namespace disktune

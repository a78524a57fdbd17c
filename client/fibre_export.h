// The exports of a fibre RVE, by the file's extension: .csv (x,y,fibre_radius), .geo (the Gmsh
// geometry, client/fibre_rve.h), .msh (meshed by the gmsh command, ASCII MSH 4.1, with the
// .geo beside it) and .inp (Abaqus, client/abaqus_inp.h, with the .geo and .msh beside it).
// Plain C++: the fibres in, files out.
#ifndef DISKTUNE_CLIENT_FIBRE_EXPORT_H_
#define DISKTUNE_CLIENT_FIBRE_EXPORT_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/fibre_rve.h"

namespace disktune {

struct FibreExport {
  std::vector<std::string> files;  // what was written, the asked-for file last
  FibreRve rve;                    // the geometry (empty for .csv)
};

// `xy`: the centres (2 a fibre) in [0, side)^2; `min_gap`: the session's gap (a mesh needs one:
// FAILED_PRECONDITION for .msh and .inp when it is 0, as touching fibres leave the matrix no
// width). INVALID_ARGUMENT for another extension; the errors of BuildFibreRve, RunGmsh and
// WriteAbaqusInp; INTERNAL when a file cannot be written.
absl::StatusOr<FibreExport> ExportFibreRve(const std::vector<double>& xy, double side,
                                           double fibre_radius, double min_gap,
                                           const std::string& path,
                                           const FibreRveOptions& options = {});

}  // namespace disktune

#endif  // DISKTUNE_CLIENT_FIBRE_EXPORT_H_

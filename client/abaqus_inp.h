// The Abaqus input file of a meshed fibre RVE: the nodes, the linear plane-strain triangles
// (CPE3) in the element sets MATRIX and FIBRES and one set FIBRE_k a fibre (its pieces on every
// side of the border together), and the periodic node pairs as ordered node sets: the k-th node of
// PBC_RIGHT is the k-th of PBC_LEFT moved by (L, 0), PBC_TOP and PBC_BOTTOM likewise by (0, L),
// the four corners apart (CORNER_00, CORNER_10, CORNER_11, CORNER_01), as the usual periodic
// boundary-condition equations take them. Plain C++: a mesh in, text out.
#ifndef DISKTUNE_CLIENT_ABAQUS_INP_H_
#define DISKTUNE_CLIENT_ABAQUS_INP_H_

#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "client/fibre_rve.h"
#include "client/gmsh_mesh.h"

namespace disktune {

// `mesh`: Gmsh's mesh of `rve.geo`; `side`: the RVE's side L. INTERNAL when a surface of the mesh
// is not one of the RVE's or when the border nodes do not pair up (the mesh is not periodic).
absl::StatusOr<std::string> WriteAbaqusInp(const GmshMesh& mesh, const FibreRve& rve, double side,
                                           std::string_view heading);

}  // namespace disktune

#endif  // DISKTUNE_CLIENT_ABAQUS_INP_H_

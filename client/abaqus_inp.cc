#include "client/abaqus_inp.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace disktune {
namespace {

// Abaqus data lines hold at most 16 values.
void AppendList(const std::vector<uint64_t>& values, std::string* out) {
  for (size_t k = 0; k < values.size(); ++k) {
    absl::StrAppend(out, values[k], k + 1 == values.size() || k % 16 == 15 ? "\n" : ", ");
  }
}

}  // namespace

absl::StatusOr<std::string> WriteAbaqusInp(const GmshMesh& mesh, const FibreRve& rve, double side,
                                           std::string_view heading) {
  std::unordered_map<uint64_t, size_t> node_index;
  node_index.reserve(mesh.nodes.size());
  for (size_t k = 0; k < mesh.nodes.size(); ++k) node_index[mesh.nodes[k].tag] = k;
  std::string out = absl::StrCat("*Heading\n", std::string(heading), "\n*Node\n");
  for (const GmshMesh::Node& node : mesh.nodes) {
    absl::StrAppendFormat(&out, "%d, %.17g, %.17g\n", node.tag, node.x, node.y);
  }
  // Elements numbered 1.. in matrix-then-fibre order, counter-clockwise.
  std::vector<uint64_t> matrix, fibres;
  std::vector<std::vector<uint64_t>> of_fibre(static_cast<size_t>(rve.fibre_count));
  std::string matrix_lines, fibre_lines;
  uint64_t next = 0;
  for (const bool want_matrix : {true, false}) {
    for (const GmshMesh::SurfaceTriangles& s : mesh.surfaces) {
      if (s.surface <= 0 || static_cast<size_t>(s.surface) >= rve.fibre_of_surface.size()) {
        return absl::InternalError(absl::StrCat("the mesh has triangles on surface ", s.surface,
                                                ", which the RVE does not have"));
      }
      const int64_t fibre = rve.fibre_of_surface[s.surface];
      if ((fibre < 0) != want_matrix) continue;
      for (std::array<uint64_t, 3> t : s.triangles) {
        const auto at = [&](uint64_t tag) -> const GmshMesh::Node* {
          const auto it = node_index.find(tag);
          return it == node_index.end() ? nullptr : &mesh.nodes[it->second];
        };
        const GmshMesh::Node *a = at(t[0]), *b = at(t[1]), *c = at(t[2]);
        if (a == nullptr || b == nullptr || c == nullptr) {
          return absl::InternalError("a triangle of the mesh names a node it does not have");
        }
        if ((b->x - a->x) * (c->y - a->y) - (b->y - a->y) * (c->x - a->x) < 0)
          std::swap(t[1], t[2]);
        const uint64_t id = ++next;
        absl::StrAppend(want_matrix ? &matrix_lines : &fibre_lines, id, ", ", t[0], ", ", t[1],
                        ", ", t[2], "\n");
        if (want_matrix) {
          matrix.push_back(id);
        } else {
          fibres.push_back(id);
          of_fibre[static_cast<size_t>(fibre)].push_back(id);
        }
      }
    }
  }
  absl::StrAppend(&out, "*Element, type=CPE3, elset=MATRIX\n", matrix_lines);
  absl::StrAppend(&out, "*Element, type=CPE3, elset=FIBRES\n", fibre_lines);
  for (size_t i = 0; i < of_fibre.size(); ++i) {
    absl::StrAppend(&out, "*Elset, elset=FIBRE_", i + 1, "\n");
    AppendList(of_fibre[i], &out);
  }

  // The border nodes, paired by position along the side.
  const double tol = 1e-9 * side;
  const auto near = [tol](double a, double b) { return std::abs(a - b) <= tol; };
  std::vector<const GmshMesh::Node*> left, right, bottom, top;
  const GmshMesh::Node* corner[2][2] = {};
  for (const GmshMesh::Node& node : mesh.nodes) {
    const bool x0 = near(node.x, 0), x1 = near(node.x, side), y0 = near(node.y, 0),
               y1 = near(node.y, side);
    if ((x0 || x1) && (y0 || y1)) {
      corner[x1][y1] = &node;
    } else if (x0) {
      left.push_back(&node);
    } else if (x1) {
      right.push_back(&node);
    } else if (y0) {
      bottom.push_back(&node);
    } else if (y1) {
      top.push_back(&node);
    }
  }
  const auto pair = [&](std::vector<const GmshMesh::Node*>& a,
                        std::vector<const GmshMesh::Node*>& b, bool by_y, const char* a_name,
                        const char* b_name) -> absl::Status {
    const auto key = [by_y](const GmshMesh::Node* n) { return by_y ? n->y : n->x; };
    const auto order = [&](const GmshMesh::Node* p, const GmshMesh::Node* q) {
      return key(p) < key(q);
    };
    std::sort(a.begin(), a.end(), order);
    std::sort(b.begin(), b.end(), order);
    if (a.size() != b.size()) {
      return absl::InternalError(
          absl::StrFormat("the mesh is not periodic: %d nodes on %s, %d on %s", a.size(), a_name,
                          b.size(), b_name));
    }
    std::vector<uint64_t> at, bt;
    for (size_t k = 0; k < a.size(); ++k) {
      if (!near(key(a[k]), key(b[k]))) {
        return absl::InternalError(absl::StrFormat(
            "the mesh is not periodic: %s node %d at %.17g has no partner on %s (nearest %.17g)",
            a_name, a[k]->tag, key(a[k]), b_name, key(b[k])));
      }
      at.push_back(a[k]->tag);
      bt.push_back(b[k]->tag);
    }
    absl::StrAppend(&out, "*Nset, nset=", a_name, ", unsorted\n");
    AppendList(at, &out);
    absl::StrAppend(&out, "*Nset, nset=", b_name, ", unsorted\n");
    AppendList(bt, &out);
    return absl::OkStatus();
  };
  absl::StrAppend(&out,
                  "** Periodic node pairs: the k-th node of PBC_RIGHT is the k-th of PBC_LEFT "
                  "moved by (L, 0) and the k-th of PBC_TOP the k-th of PBC_BOTTOM moved by (0, L), "
                  "L = ",
                  absl::StrFormat("%.17g", side), "; corners apart.\n");
  if (absl::Status s = pair(left, right, true, "PBC_LEFT", "PBC_RIGHT"); !s.ok()) return s;
  if (absl::Status s = pair(bottom, top, false, "PBC_BOTTOM", "PBC_TOP"); !s.ok()) return s;
  const char* corner_names[2][2] = {{"CORNER_00", "CORNER_01"}, {"CORNER_10", "CORNER_11"}};
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) {
      if (corner[i][j] == nullptr) {
        return absl::InternalError(
            absl::StrCat("the mesh has no node at corner ", corner_names[i][j]));
      }
      absl::StrAppend(&out, "*Nset, nset=", corner_names[i][j], "\n", corner[i][j]->tag, "\n");
    }
  }
  return out;
}

}  // namespace disktune

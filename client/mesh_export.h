// Mesh files for viewers (OBJ, OFF, PLY, legacy VTK), from the triangles GetMesh streams and the
// vertices StreamPoints streams. No protobuf here: plain arrays in, text out.
#ifndef DISKTUNE_CLIENT_MESH_EXPORT_H_
#define DISKTUNE_CLIENT_MESH_EXPORT_H_

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace disktune {

struct PlanarMesh {
  std::vector<double> xy;          // 2 per vertex
  std::vector<int32_t> triangles;  // 3 per triangle, 0-based
  std::vector<double> z;           // 1 per vertex for a surface mesh; empty: z = 0
  int64_t vertex_count() const { return static_cast<int64_t>(xy.size() / 2); }
  int64_t triangle_count() const { return static_cast<int64_t>(triangles.size() / 3); }
};

// The planar mesh of `xy` and `triangles`. On the torus (`offsets` has 6 entries a triangle,
// `period` > 0) the triangles are unwrapped: a corner with a non-zero offset becomes a copy of
// its vertex shifted by period * (ox, oy), one copy per distinct (vertex, offset), appended after
// the originals, so the file is a planar mesh with no triangle across the square. Returns false
// when an index or the offsets' length is inconsistent.
bool UnwrapMesh(const std::vector<double>& xy, const std::vector<int32_t>& triangles,
                const std::vector<int32_t>& offsets, double period, PlanarMesh* out);

enum class MeshFormat { kObj, kOff, kPly, kVtk };

// By the file name's extension (.obj, .off, .ply, .vtk, any case); false for others.
bool MeshFormatForPath(const std::string& path, MeshFormat* format);

// Writes `mesh` (its z, or 0 when it has none) with 17 significant digits: OBJ "v x y 0" and
// 1-based "f a b c" lines; OFF; ASCII PLY 1.0 (double x y z, faces as a uchar-counted int list);
// legacy VTK 3.0 ASCII POLYDATA (POINTS and POLYGONS), which ParaView reads.
void WriteMesh(const PlanarMesh& mesh, MeshFormat format, std::ostream& out);

}  // namespace disktune

#endif  // DISKTUNE_CLIENT_MESH_EXPORT_H_

#include "client/mesh_export.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <unordered_map>

namespace disktune {
namespace {

std::string Number(double v) {
  char buffer[32];
  const auto result =
      std::to_chars(buffer, buffer + sizeof(buffer), v, std::chars_format::general, 17);
  return std::string(buffer, result.ptr);
}

}  // namespace

bool UnwrapMesh(const std::vector<double>& xy, const std::vector<int32_t>& triangles,
                const std::vector<int32_t>& offsets, double period, PlanarMesh* out) {
  const int64_t n = static_cast<int64_t>(xy.size() / 2);
  if (xy.size() % 2 != 0 || triangles.size() % 3 != 0) return false;
  const bool periodic = period > 0;
  if (periodic ? offsets.size() != 2 * triangles.size() : !offsets.empty()) return false;
  out->xy = xy;
  out->triangles.clear();
  out->triangles.reserve(triangles.size());
  // (vertex, offset) -> copy; offsets are within a period or two, so 8 bits each suffice.
  std::unordered_map<int64_t, int32_t> copies;
  for (size_t c = 0; c < triangles.size(); ++c) {
    const int32_t v = triangles[c];
    if (v < 0 || v >= n) return false;
    const int32_t ox = periodic ? offsets[2 * c] : 0;
    const int32_t oy = periodic ? offsets[2 * c + 1] : 0;
    if (ox == 0 && oy == 0) {
      out->triangles.push_back(v);
      continue;
    }
    if (ox < -127 || ox > 127 || oy < -127 || oy > 127) return false;
    const int64_t key = (int64_t{v} << 16) | ((ox + 128) << 8) | (oy + 128);
    const auto [it, inserted] = copies.try_emplace(key, static_cast<int32_t>(out->xy.size() / 2));
    if (inserted) {
      out->xy.push_back(xy[2 * v] + period * ox);
      out->xy.push_back(xy[2 * v + 1] + period * oy);
    }
    out->triangles.push_back(it->second);
  }
  return true;
}

bool MeshFormatForPath(const std::string& path, MeshFormat* format) {
  const size_t dot = path.rfind('.');
  if (dot == std::string::npos) return false;
  std::string ext = path.substr(dot + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == "obj") {
    *format = MeshFormat::kObj;
  } else if (ext == "off") {
    *format = MeshFormat::kOff;
  } else if (ext == "ply") {
    *format = MeshFormat::kPly;
  } else if (ext == "vtk") {
    *format = MeshFormat::kVtk;
  } else {
    return false;
  }
  return true;
}

void WriteMesh(const PlanarMesh& mesh, MeshFormat format, std::ostream& out) {
  const int64_t nv = mesh.vertex_count();
  const bool has_z = static_cast<int64_t>(mesh.z.size()) == nv;
  // The vertex's coordinates, space-separated.
  const auto xyz = [&](int64_t i) {
    return Number(mesh.xy[2 * i]) + ' ' + Number(mesh.xy[2 * i + 1]) + ' ' +
           (has_z ? Number(mesh.z[i]) : std::string("0"));
  };
  const int64_t nt = mesh.triangle_count();
  const auto& t = mesh.triangles;
  switch (format) {
    case MeshFormat::kObj:
      out << "# disktune mesh: " << nv << " vertices, " << nt << " triangles\n";
      for (int64_t i = 0; i < nv; ++i) {
        out << "v " << xyz(i) << '\n';
      }
      for (int64_t i = 0; i < nt; ++i) {
        out << "f " << t[3 * i] + 1 << ' ' << t[3 * i + 1] + 1 << ' ' << t[3 * i + 2] + 1 << '\n';
      }
      break;
    case MeshFormat::kOff:
      out << "OFF\n" << nv << ' ' << nt << " 0\n";
      for (int64_t i = 0; i < nv; ++i) {
        out << xyz(i) << '\n';
      }
      for (int64_t i = 0; i < nt; ++i) {
        out << "3 " << t[3 * i] << ' ' << t[3 * i + 1] << ' ' << t[3 * i + 2] << '\n';
      }
      break;
    case MeshFormat::kPly:
      out << "ply\nformat ascii 1.0\ncomment disktune mesh\nelement vertex " << nv
          << "\nproperty double x\nproperty double y\nproperty double z\nelement face " << nt
          << "\nproperty list uchar int vertex_indices\nend_header\n";
      for (int64_t i = 0; i < nv; ++i) {
        out << xyz(i) << '\n';
      }
      for (int64_t i = 0; i < nt; ++i) {
        out << "3 " << t[3 * i] << ' ' << t[3 * i + 1] << ' ' << t[3 * i + 2] << '\n';
      }
      break;
    case MeshFormat::kVtk:
      out << "# vtk DataFile Version 3.0\ndisktune mesh\nASCII\nDATASET POLYDATA\nPOINTS " << nv
          << " double\n";
      for (int64_t i = 0; i < nv; ++i) {
        out << xyz(i) << '\n';
      }
      out << "POLYGONS " << nt << ' ' << 4 * nt << '\n';
      for (int64_t i = 0; i < nt; ++i) {
        out << "3 " << t[3 * i] << ' ' << t[3 * i + 1] << ' ' << t[3 * i + 2] << '\n';
      }
      break;
  }
}

}  // namespace disktune

#include "client/mesh_reader.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "server/engine/base/status_macros.h"
#include "server/engine/domain/surface_mesh.h"

namespace disktune::cli {
namespace {

// The text of a file split into lines of whitespace-separated tokens, 1-based line numbers kept.
struct Line {
  int64_t number = 0;
  std::vector<absl::string_view> tokens;
};

std::vector<Line> TokenLines(absl::string_view text, bool hash_comments) {
  std::vector<Line> lines;
  int64_t number = 0;
  size_t start = 0;
  while (start <= text.size()) {
    size_t end = text.find('\n', start);
    if (end == absl::string_view::npos) end = text.size();
    absl::string_view line = text.substr(start, end - start);
    ++number;
    if (hash_comments) line = line.substr(0, std::min(line.size(), line.find('#')));
    Line out{number, {}};
    size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
      size_t j = i;
      while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
      if (j > i) out.tokens.push_back(line.substr(i, j - i));
      i = j;
    }
    if (!out.tokens.empty()) lines.push_back(std::move(out));
    start = end + 1;
  }
  return lines;
}

absl::Status Error(const std::string& name, int64_t line, absl::string_view message) {
  return absl::InvalidArgumentError(absl::StrCat(name, ":", line, ": ", message));
}

// The whole token as a double (nan and inf pass: the server judges them, with the vertex).
bool ParseDouble(absl::string_view token, double* out) {
  const std::string text(token);
  char* end = nullptr;
  errno = 0;
  *out = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size() && !text.empty();
}

bool ParseInt(absl::string_view token, int64_t* out) {
  const std::string text(token);
  char* end = nullptr;
  errno = 0;
  *out = std::strtoll(text.c_str(), &end, 10);
  return errno == 0 && end == text.c_str() + text.size() && !text.empty();
}

absl::Status CheckCounts(const std::string& name, int64_t line, int64_t vertices, int64_t faces) {
  if (vertices < 0 || faces < 0) return Error(name, line, "negative element count");
  if (vertices > kMaxSurfaceVertices) {
    return Error(
        name, line,
        absl::StrCat(vertices, " vertices; the server accepts at most ", kMaxSurfaceVertices));
  }
  if (faces > kMaxSurfaceTriangles) {
    return Error(name, line,
                 absl::StrCat(faces, " faces; the server accepts at most ", kMaxSurfaceTriangles,
                              " triangles"));
  }
  return absl::OkStatus();
}

// Appends the fan of triangles of a polygon; refuses more triangles than the server takes.
absl::Status AddPolygon(const std::vector<int64_t>& polygon, const std::string& name, int64_t line,
                        MeshData* mesh) {
  if (polygon.size() < 3) {
    return Error(name, line,
                 absl::StrCat("a face needs at least 3 vertices, got ", polygon.size()));
  }
  for (const int64_t v : polygon) {
    if (v < 0 || v > std::numeric_limits<int32_t>::max()) {
      return Error(name, line, absl::StrCat("vertex index ", v, " is out of range"));
    }
  }
  for (size_t k = 1; k + 1 < polygon.size(); ++k) {
    mesh->indices.push_back(static_cast<int32_t>(polygon[0]));
    mesh->indices.push_back(static_cast<int32_t>(polygon[k]));
    mesh->indices.push_back(static_cast<int32_t>(polygon[k + 1]));
  }
  if (static_cast<int64_t>(mesh->indices.size()) > 3 * kMaxSurfaceTriangles) {
    return Error(name, line,
                 absl::StrCat("more than ", kMaxSurfaceTriangles,
                              " triangles; the server accepts at most that"));
  }
  return absl::OkStatus();
}

absl::Status ReadVertex(const Line& line, size_t first, const std::string& name, MeshData* mesh) {
  if (line.tokens.size() < first + 3) {
    return Error(name, line.number, "a vertex needs three coordinates x y z");
  }
  for (size_t k = first; k < first + 3; ++k) {
    double c = 0;
    if (!ParseDouble(line.tokens[k], &c)) {
      return Error(name, line.number, absl::StrCat("\"", line.tokens[k], "\" is not a number"));
    }
    mesh->coordinates.push_back(c);
  }
  return absl::OkStatus();
}

absl::StatusOr<MeshData> ReadOff(absl::string_view text, const std::string& name) {
  const std::vector<Line> lines = TokenLines(text, /*hash_comments=*/true);
  if (lines.empty() || lines[0].tokens[0] != "OFF") {
    return Error(name, lines.empty() ? 1 : lines[0].number, "an OFF file starts with \"OFF\"");
  }
  // The counts follow OFF on its line or on the next one.
  size_t at = 0;
  std::vector<absl::string_view> counts(lines[0].tokens.begin() + 1, lines[0].tokens.end());
  if (counts.empty()) {
    if (lines.size() < 2) return Error(name, lines[0].number, "missing vertex and face counts");
    at = 1;
    counts = lines[1].tokens;
  }
  int64_t nv = 0, nf = 0;
  if (counts.size() < 2 || !ParseInt(counts[0], &nv) || !ParseInt(counts[1], &nf)) {
    return Error(name, lines[at].number, "expected the counts: vertices faces [edges]");
  }
  RETURN_IF_ERROR(CheckCounts(name, lines[at].number, nv, nf));
  if (static_cast<int64_t>(lines.size() - at - 1) < nv + nf) {
    return Error(
        name, lines.back().number,
        absl::StrCat("the header announces ", nv, " vertices and ", nf,
                     " faces but the file ends after ", lines.size() - at - 1, " lines of them"));
  }
  MeshData mesh;
  mesh.coordinates.reserve(static_cast<size_t>(3 * nv));
  for (int64_t i = 0; i < nv; ++i) {
    RETURN_IF_ERROR(ReadVertex(lines[at + 1 + static_cast<size_t>(i)], 0, name, &mesh));
  }
  std::vector<int64_t> polygon;
  for (int64_t f = 0; f < nf; ++f) {
    const Line& line = lines[at + 1 + static_cast<size_t>(nv + f)];
    int64_t n = 0;
    if (!ParseInt(line.tokens[0], &n) || n < 0 || line.tokens.size() < static_cast<size_t>(n) + 1) {
      return Error(name, line.number, "a face is: n i_1 ... i_n");
    }
    polygon.assign(static_cast<size_t>(n), 0);
    for (int64_t k = 0; k < n; ++k) {
      if (!ParseInt(line.tokens[static_cast<size_t>(k) + 1], &polygon[static_cast<size_t>(k)])) {
        return Error(name, line.number,
                     absl::StrCat("\"", line.tokens[static_cast<size_t>(k) + 1],
                                  "\" is not a vertex index"));
      }
    }
    RETURN_IF_ERROR(AddPolygon(polygon, name, line.number, &mesh));
  }
  return mesh;
}

absl::StatusOr<MeshData> ReadObj(absl::string_view text, const std::string& name) {
  MeshData mesh;
  std::vector<int64_t> polygon;
  for (const Line& line : TokenLines(text, /*hash_comments=*/true)) {
    if (line.tokens[0] == "v") {
      RETURN_IF_ERROR(ReadVertex(line, 1, name, &mesh));
      if (static_cast<int64_t>(mesh.coordinates.size()) > 3 * kMaxSurfaceVertices) {
        return Error(name, line.number,
                     absl::StrCat("more than ", kMaxSurfaceVertices,
                                  " vertices; the server accepts at most that"));
      }
    } else if (line.tokens[0] == "f") {
      polygon.clear();
      const auto count = static_cast<int64_t>(mesh.coordinates.size() / 3);
      for (size_t k = 1; k < line.tokens.size(); ++k) {
        // i, i/t, i//n or i/t/n: the vertex is before the first slash; negative counts back.
        const absl::string_view ref = line.tokens[k].substr(0, line.tokens[k].find('/'));
        int64_t v = 0;
        if (!ParseInt(ref, &v) || v == 0) {
          return Error(name, line.number,
                       absl::StrCat("\"", line.tokens[k], "\" is not a vertex reference"));
        }
        polygon.push_back(v > 0 ? v - 1 : count + v);
      }
      RETURN_IF_ERROR(AddPolygon(polygon, name, line.number, &mesh));
    }
    // Normals, texture coordinates, groups, materials and lines carry nothing for the domain.
  }
  if (mesh.indices.empty()) return Error(name, 1, "no face (\"f\" line) in the OBJ file");
  return mesh;
}

// PLY (Turk 1994): a header of elements and their properties, then the data in ASCII or in
// binary little-endian.
struct PlyProperty {
  std::string name;
  std::string type;        // the value's type, or the list's item type
  std::string count_type;  // set for lists
};
struct PlyElement {
  std::string name;
  int64_t count = 0;
  std::vector<PlyProperty> properties;
};

int PlyTypeSize(const std::string& type) {
  if (type == "char" || type == "uchar" || type == "int8" || type == "uint8") return 1;
  if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
  if (type == "int" || type == "uint" || type == "int32" || type == "uint32" || type == "float" ||
      type == "float32") {
    return 4;
  }
  if (type == "double" || type == "float64") return 8;
  return 0;
}

// The values of the body, one at a time, from text or from little-endian bytes.
class PlyBody {
 public:
  PlyBody(absl::string_view body, bool binary, int64_t first_line, std::string name)
      : binary_(binary), bytes_(body), name_(std::move(name)) {
    if (!binary) lines_ = TokenLines(body, /*hash_comments=*/false);
    for (Line& line : lines_) line.number += first_line - 1;
    offset_base_ = 0;
  }
  absl::StatusOr<double> Next(const std::string& type) {
    if (!binary_) {
      while (line_ < lines_.size() && token_ >= lines_[line_].tokens.size()) {
        ++line_;
        token_ = 0;
      }
      if (line_ >= lines_.size()) return Error(name_, Where(), "the data ends early");
      double v = 0;
      const absl::string_view token = lines_[line_].tokens[token_++];
      if (!ParseDouble(token, &v)) {
        return Error(name_, Where(), absl::StrCat("\"", token, "\" is not a number"));
      }
      return v;
    }
    const auto size = static_cast<size_t>(PlyTypeSize(type));
    if (offset_ + size > bytes_.size()) {
      return absl::InvalidArgumentError(
          absl::StrCat(name_, ": byte ", offset_, ": the binary data ends early"));
    }
    const char* p = bytes_.data() + offset_;
    offset_ += size;
    return Decode(p, type);
  }
  int64_t Where() const {
    if (binary_) return static_cast<int64_t>(offset_);
    return line_ < lines_.size() ? lines_[line_].number
                                 : (lines_.empty() ? 0 : lines_.back().number);
  }
  bool binary() const { return binary_; }

 private:
  template <typename T>
  static double Load(const char* p) {
    T v;
    std::memcpy(&v, p, sizeof v);  // this client runs on little-endian machines (x86-64, arm64)
    return static_cast<double>(v);
  }
  static double Decode(const char* p, const std::string& type) {
    if (type == "char" || type == "int8") return Load<int8_t>(p);
    if (type == "uchar" || type == "uint8") return Load<uint8_t>(p);
    if (type == "short" || type == "int16") return Load<int16_t>(p);
    if (type == "ushort" || type == "uint16") return Load<uint16_t>(p);
    if (type == "int" || type == "int32") return Load<int32_t>(p);
    if (type == "uint" || type == "uint32") return Load<uint32_t>(p);
    if (type == "float" || type == "float32") return Load<float>(p);
    return Load<double>(p);
  }

  bool binary_;
  absl::string_view bytes_;
  std::string name_;
  std::vector<Line> lines_;
  size_t line_ = 0;
  size_t token_ = 0;
  size_t offset_ = 0;
  size_t offset_base_ = 0;
};

absl::StatusOr<MeshData> ReadPly(absl::string_view text, const std::string& name) {
  if (text.substr(0, 3) != "ply") return Error(name, 1, "a PLY file starts with \"ply\"");
  const size_t end = text.find("end_header");
  if (end == absl::string_view::npos) return Error(name, 1, "no end_header line");
  size_t body_start = text.find('\n', end);
  body_start = body_start == absl::string_view::npos ? text.size() : body_start + 1;
  const std::vector<Line> header = TokenLines(text.substr(0, body_start), /*hash_comments=*/false);
  bool binary = false;
  std::vector<PlyElement> elements;
  for (const Line& line : header) {
    const absl::string_view key = line.tokens[0];
    if (key == "format") {
      if (line.tokens.size() < 2) return Error(name, line.number, "format needs a kind");
      if (line.tokens[1] == "binary_little_endian") {
        binary = true;
      } else if (line.tokens[1] != "ascii") {
        return Error(name, line.number,
                     absl::StrCat("format ", line.tokens[1],
                                  " is not read; use ascii or binary_little_endian"));
      }
    } else if (key == "element") {
      int64_t count = 0;
      if (line.tokens.size() < 3 || !ParseInt(line.tokens[2], &count) || count < 0) {
        return Error(name, line.number, "an element is: element NAME COUNT");
      }
      elements.push_back({std::string(line.tokens[1]), count, {}});
    } else if (key == "property") {
      if (elements.empty()) return Error(name, line.number, "a property before any element");
      PlyProperty property;
      if (line.tokens.size() >= 5 && line.tokens[1] == "list") {
        property = {std::string(line.tokens[4]), std::string(line.tokens[3]),
                    std::string(line.tokens[2])};
        if (PlyTypeSize(property.count_type) == 0) {
          return Error(name, line.number, absl::StrCat("unknown type ", property.count_type));
        }
      } else if (line.tokens.size() >= 3) {
        property = {std::string(line.tokens[2]), std::string(line.tokens[1]), ""};
      } else {
        return Error(name, line.number, "a property is: property TYPE NAME");
      }
      if (PlyTypeSize(property.type) == 0) {
        return Error(name, line.number, absl::StrCat("unknown type ", property.type));
      }
      elements.back().properties.push_back(std::move(property));
    }
  }
  const int64_t header_lines = header.empty() ? 0 : header.back().number;
  int64_t nv = 0, nf = 0;
  for (const PlyElement& e : elements) {
    if (e.name == "vertex") nv = e.count;
    if (e.name == "face") nf = e.count;
  }
  RETURN_IF_ERROR(CheckCounts(name, header_lines, nv, nf));
  PlyBody body(text.substr(body_start), binary, header_lines + 1, name);
  auto fail = [&](absl::string_view message) {
    return body.binary() ? absl::InvalidArgumentError(
                               absl::StrCat(name, ": byte ", body.Where(), ": ", message))
                         : Error(name, body.Where(), message);
  };
  MeshData mesh;
  std::vector<int64_t> polygon;
  for (const PlyElement& e : elements) {
    int xyz[3] = {-1, -1, -1};
    int list = -1;
    for (size_t k = 0; k < e.properties.size(); ++k) {
      const PlyProperty& p = e.properties[k];
      if (p.count_type.empty()) {
        if (p.name == "x") xyz[0] = static_cast<int>(k);
        if (p.name == "y") xyz[1] = static_cast<int>(k);
        if (p.name == "z") xyz[2] = static_cast<int>(k);
      } else if (p.name == "vertex_indices" || p.name == "vertex_index") {
        list = static_cast<int>(k);
      }
    }
    if (e.name == "vertex" && (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0)) {
      return Error(name, header_lines, "the vertex element needs properties x, y and z");
    }
    if (e.name == "face" && list < 0) {
      return Error(name, header_lines, "the face element needs a list property vertex_indices");
    }
    for (int64_t row = 0; row < e.count; ++row) {
      double point[3] = {0, 0, 0};
      const int64_t row_line = body.Where();
      for (size_t k = 0; k < e.properties.size(); ++k) {
        const PlyProperty& p = e.properties[k];
        if (p.count_type.empty()) {
          absl::StatusOr<double> v = body.Next(p.type);
          if (!v.ok()) return v.status();
          for (int c = 0; c < 3; ++c) {
            if (xyz[c] == static_cast<int>(k)) point[c] = *v;
          }
          continue;
        }
        absl::StatusOr<double> n = body.Next(p.count_type);
        if (!n.ok()) return n.status();
        if (!(*n >= 0 && *n <= 1e6) || *n != std::floor(*n)) {
          return fail(absl::StrCat("a list length of ", *n));
        }
        polygon.clear();
        for (int64_t i = 0; i < static_cast<int64_t>(*n); ++i) {
          absl::StatusOr<double> v = body.Next(p.type);
          if (!v.ok()) return v.status();
          if (*v != std::floor(*v) || !(std::abs(*v) < 1e10)) {
            return fail(absl::StrCat(*v, " is not a vertex index"));
          }
          polygon.push_back(static_cast<int64_t>(*v));
        }
        if (e.name == "face" && static_cast<int>(k) == list) {
          RETURN_IF_ERROR(AddPolygon(polygon, name, row_line, &mesh));
        }
      }
      if (e.name == "vertex") mesh.coordinates.insert(mesh.coordinates.end(), point, point + 3);
    }
  }
  return mesh;
}

}  // namespace

absl::StatusOr<MeshData> ReadMesh(const std::string& bytes, const std::string& format,
                                  const std::string& name) {
  if (format == "off") return ReadOff(bytes, name);
  if (format == "obj") return ReadObj(bytes, name);
  if (format == "ply") return ReadPly(bytes, name);
  return absl::InvalidArgumentError(
      absl::StrCat(name, ": unknown mesh format \"", format, "\"; use .off, .obj or .ply"));
}

absl::StatusOr<MeshData> ReadMeshFile(const std::string& path) {
  const size_t dot = path.rfind('.');
  std::string format = dot == std::string::npos ? "" : path.substr(dot + 1);
  std::transform(format.begin(), format.end(), format.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (format != "off" && format != "obj" && format != "ply") {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": the mesh format is taken from the extension: .off, .obj or .ply"));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat(path, ": cannot open the file"));
  std::stringstream bytes;
  bytes << in.rdbuf();
  return ReadMesh(bytes.str(), format, path);
}

absl::StatusOr<std::vector<double>> ReadVertexRadii(const std::string& text,
                                                    const std::string& name, size_t vertex_count) {
  std::vector<double> radii;
  radii.reserve(vertex_count);
  int64_t line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    if (const size_t hash = line.find('#'); hash != absl::string_view::npos) {
      line = line.substr(0, hash);
    }
    for (const absl::string_view token :
         absl::StrSplit(line, absl::ByAnyChar(" \t\r\f\v"), absl::SkipEmpty())) {
      double r = 0;
      if (!ParseDouble(token, &r)) {
        return Error(name, line_number, absl::StrCat("\"", token, "\" is not a number"));
      }
      if (radii.size() == vertex_count) {
        return Error(name, line_number,
                     absl::StrCat("more radii than the mesh's ", vertex_count,
                                  " vertices (one radius per vertex)"));
      }
      radii.push_back(r);
    }
  }
  if (radii.size() != vertex_count) {
    return absl::InvalidArgumentError(absl::StrCat(name, ": holds ", radii.size(),
                                                   " radii; the mesh has ", vertex_count,
                                                   " vertices (one radius per vertex)"));
  }
  return radii;
}

absl::StatusOr<std::vector<double>> ReadVertexRadiiFile(const std::string& path,
                                                        size_t vertex_count) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat(path, ": cannot open the file"));
  std::stringstream bytes;
  bytes << in.rdbuf();
  return ReadVertexRadii(bytes.str(), path, vertex_count);
}

}  // namespace disktune::cli

#include "client/gmsh_mesh.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "absl/strings/str_cat.h"

extern char** environ;

namespace disktune {
namespace {

// Whitespace-separated tokens of the file, one at a time.
class Tokens {
 public:
  explicit Tokens(std::string_view text) : text_(text) {}

  std::string_view Next() {
    while (pos_ < text_.size() && IsSpace(text_[pos_])) ++pos_;
    const size_t start = pos_;
    while (pos_ < text_.size() && !IsSpace(text_[pos_])) ++pos_;
    return text_.substr(start, pos_ - start);
  }
  bool Number(uint64_t* out) {
    const std::string token(Next());
    char* end = nullptr;
    errno = 0;
    *out = std::strtoull(token.c_str(), &end, 10);
    return !token.empty() && *end == '\0' && errno == 0;
  }
  bool Number(double* out) {
    const std::string token(Next());
    char* end = nullptr;
    *out = std::strtod(token.c_str(), &end);
    return !token.empty() && *end == '\0';
  }
  // Skips to just after the line that starts with `marker`.
  bool SkipPast(std::string_view marker) {
    for (std::string_view t = Next(); !t.empty(); t = Next()) {
      if (t == marker) return true;
    }
    return false;
  }
  void SkipLine() {
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
  }

 private:
  static bool IsSpace(char c) { return c == ' ' || c == '\n' || c == '\r' || c == '\t'; }
  std::string_view text_;
  size_t pos_ = 0;
};

absl::Status Malformed(std::string_view where) {
  return absl::InvalidArgumentError(absl::StrCat("malformed MSH 4.1 file: ", std::string(where)));
}

}  // namespace

absl::StatusOr<GmshMesh> ReadGmshMsh41(std::string_view text) {
  GmshMesh mesh;
  {
    Tokens t(text);
    if (t.Next() != "$MeshFormat" || t.Next() != "4.1") {
      return absl::InvalidArgumentError(
          "not an MSH 4.1 file (its first line is not $MeshFormat 4.1)");
    }
    uint64_t binary = 1;
    if (!t.Number(&binary) || binary != 0) {
      return absl::InvalidArgumentError("the MSH file is binary; an ASCII one is needed");
    }
  }
  {
    Tokens t(text);
    if (!t.SkipPast("$Nodes")) return Malformed("no $Nodes section");
    uint64_t blocks = 0, count = 0, min_tag = 0, max_tag = 0;
    if (!t.Number(&blocks) || !t.Number(&count) || !t.Number(&min_tag) || !t.Number(&max_tag)) {
      return Malformed("$Nodes header");
    }
    mesh.nodes.reserve(count);
    for (uint64_t b = 0; b < blocks; ++b) {
      uint64_t dim = 0, entity = 0, parametric = 0, n = 0;
      if (!t.Number(&dim) || !t.Number(&entity) || !t.Number(&parametric) || !t.Number(&n)) {
        return Malformed("a $Nodes block header");
      }
      const size_t first = mesh.nodes.size();
      for (uint64_t k = 0; k < n; ++k) {
        GmshMesh::Node node;
        if (!t.Number(&node.tag)) return Malformed("a node tag");
        mesh.nodes.push_back(node);
      }
      for (uint64_t k = 0; k < n; ++k) {
        double z = 0, u = 0;
        GmshMesh::Node& node = mesh.nodes[first + k];
        if (!t.Number(&node.x) || !t.Number(&node.y) || !t.Number(&z)) {
          return Malformed("node coordinates");
        }
        for (uint64_t p = 0; parametric != 0 && p < dim; ++p) {
          if (!t.Number(&u)) return Malformed("parametric node coordinates");
        }
      }
    }
  }
  {
    Tokens t(text);
    if (!t.SkipPast("$Elements")) return Malformed("no $Elements section");
    uint64_t blocks = 0, count = 0, min_tag = 0, max_tag = 0;
    if (!t.Number(&blocks) || !t.Number(&count) || !t.Number(&min_tag) || !t.Number(&max_tag)) {
      return Malformed("$Elements header");
    }
    for (uint64_t b = 0; b < blocks; ++b) {
      uint64_t dim = 0, entity = 0, type = 0, n = 0;
      if (!t.Number(&dim) || !t.Number(&entity) || !t.Number(&type) || !t.Number(&n)) {
        return Malformed("an $Elements block header");
      }
      // Nodes per element of the types a 2D linear mesh holds: point, line, triangle, quad.
      const int nodes_of_type = type == 15 ? 1 : type == 1 ? 2 : type == 2 ? 3 : type == 3 ? 4 : 0;
      if (nodes_of_type == 0) {
        return absl::InvalidArgumentError(absl::StrCat("the MSH file holds elements of type ", type,
                                                       "; only linear 2D meshes are read"));
      }
      GmshMesh::SurfaceTriangles* surface = nullptr;
      if (type == 2) {
        mesh.surfaces.push_back({static_cast<int>(entity), {}});
        surface = &mesh.surfaces.back();
        surface->triangles.reserve(n);
      }
      for (uint64_t k = 0; k < n; ++k) {
        uint64_t tag = 0, node[4] = {};
        if (!t.Number(&tag)) return Malformed("an element tag");
        for (int v = 0; v < nodes_of_type; ++v) {
          if (!t.Number(&node[v])) return Malformed("element nodes");
        }
        if (surface != nullptr) surface->triangles.push_back({node[0], node[1], node[2]});
      }
    }
  }
  {
    Tokens t(text);
    if (t.SkipPast("$Periodic")) {
      uint64_t links = 0;
      if (!t.Number(&links)) return Malformed("$Periodic header");
      for (uint64_t l = 0; l < links; ++l) {
        uint64_t dim = 0, entity = 0, master = 0, affine = 0, n = 0;
        if (!t.Number(&dim) || !t.Number(&entity) || !t.Number(&master) || !t.Number(&affine)) {
          return Malformed("a periodic link");
        }
        for (uint64_t k = 0; k < affine; ++k) {
          double value = 0;
          if (!t.Number(&value)) return Malformed("a periodic link's transform");
        }
        if (!t.Number(&n)) return Malformed("a periodic link's node count");
        for (uint64_t k = 0; k < n; ++k) {
          uint64_t a = 0, b = 0;
          if (!t.Number(&a) || !t.Number(&b)) return Malformed("periodic nodes");
          mesh.periodic_nodes.push_back({a, b});
        }
      }
    }
  }
  return mesh;
}

absl::Status RunGmsh(const std::string& geo_path, const std::string& msh_path,
                     const std::string& log_path) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  std::vector<std::string> args = {"gmsh",  geo_path, "-2",     "-format",
                                   "msh41", "-o",     msh_path, "-nopopup"};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = posix_spawnp(&pid, "gmsh", &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) {
    return absl::FailedPreconditionError(absl::StrCat(
        "could not run gmsh (", std::strerror(spawned),
        "): install Gmsh (Debian's gmsh package, deploy/install-deps.sh) or export the .geo and "
        "mesh it yourself"));
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return absl::InternalError("lost the gmsh process");
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    // Gmsh exits 0 even when meshing a surface failed; its log says so.
    std::ifstream log(log_path);
    std::string line;
    while (std::getline(log, line)) {
      if (line.rfind("Error", 0) == 0) {
        return absl::InternalError(absl::StrCat("gmsh failed: ", line, " (log: ", log_path, ")"));
      }
    }
    return absl::OkStatus();
  }
  std::ifstream log(log_path);
  std::stringstream text;
  text << log.rdbuf();
  std::string tail = text.str();
  if (tail.size() > 600) tail = tail.substr(tail.size() - 600);
  return absl::InternalError(absl::StrCat("gmsh failed (exit status ",
                                          WIFEXITED(status) ? WEXITSTATUS(status) : -1,
                                          "); the end of its log (", log_path, "):\n", tail));
}

}  // namespace disktune

// Small triangle meshes built in the tests: a cube, an open square patch, an icosphere and a
// torus, each as vertices and triangles ready for SurfaceMesh::Create. No gtest here: the
// surface benchmark builds its sphere with it too.
#ifndef DISKTUNE_TESTS_ENGINE_SURFACE_TEST_UTIL_H_
#define DISKTUNE_TESTS_ENGINE_SURFACE_TEST_UTIL_H_

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numbers>
#include <utility>
#include <vector>

#include "server/engine/domain/surface_mesh.h"

namespace disktune {

struct RawMesh {
  std::vector<Point3> vertices;
  std::vector<MeshTriangle> triangles;
};

inline SurfaceMesh MakeSurface(RawMesh raw) {
  absl::StatusOr<SurfaceMesh> mesh =
      SurfaceMesh::Create(std::move(raw.vertices), std::move(raw.triangles));
  if (!mesh.ok()) {  // a builder's bug: stop loudly
    std::fprintf(stderr, "bad test mesh: %s\n", mesh.status().ToString().c_str());
    std::abort();
  }
  return *std::move(mesh);
}

// The cube [0, side]^3, two triangles a face, outward.
inline RawMesh CubeMesh(double side = 1) {
  RawMesh m;
  for (int i = 0; i < 8; ++i) {
    m.vertices.push_back({side * (i & 1), side * ((i >> 1) & 1), side * ((i >> 2) & 1)});
  }
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.push_back({q[0], q[1], q[2]});
    m.triangles.push_back({q[0], q[2], q[3]});
  }
  return m;
}

// The open square [0, side]^2 x {0}, an n x n grid of quads split in two.
inline RawMesh SquarePatchMesh(double side = 1, int n = 2) {
  RawMesh m;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) m.vertices.push_back({side * i / n, side * j / n, 0});
  }
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i;
      m.triangles.push_back({a, a + 1, a + n + 2});
      m.triangles.push_back({a, a + n + 2, a + n + 1});
    }
  }
  return m;
}

// An icosahedron refined `levels` times (each triangle into four), projected on the sphere.
inline RawMesh IcosphereMesh(double radius = 1, int levels = 1) {
  const double t = (1 + std::sqrt(5.0)) / 2;
  RawMesh m;
  m.vertices = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  m.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                 {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                 {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                 {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<int, int>, int> midpoints;
    auto mid = [&](int a, int b) {
      const std::pair<int, int> key{std::min(a, b), std::max(a, b)};
      auto [it, inserted] = midpoints.try_emplace(key, static_cast<int>(m.vertices.size()));
      if (inserted) m.vertices.push_back(Midpoint(m.vertices[a], m.vertices[b]));
      return it->second;
    };
    std::vector<MeshTriangle> next;
    for (const MeshTriangle& f : m.triangles) {
      const int ab = mid(f[0], f[1]), bc = mid(f[1], f[2]), ca = mid(f[2], f[0]);
      next.push_back({f[0], ab, ca});
      next.push_back({f[1], bc, ab});
      next.push_back({f[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    m.triangles = std::move(next);
  }
  for (Point3& p : m.vertices) {
    const double s = radius / Length(p - Point3{});
    p = {s * p.x, s * p.y, s * p.z};
  }
  return m;
}

// A torus of radii major > minor about the z axis, nu x nv quads split in two.
inline RawMesh TorusMesh(double major = 1, double minor = 0.4, int nu = 16, int nv = 8) {
  RawMesh m;
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      const double u = 2 * std::numbers::pi * i / nu, v = 2 * std::numbers::pi * j / nv;
      m.vertices.push_back({(major + minor * std::cos(v)) * std::cos(u),
                            (major + minor * std::cos(v)) * std::sin(u), minor * std::sin(v)});
    }
  }
  auto id = [&](int i, int j) { return ((i + nu) % nu) * nv + (j + nv) % nv; };
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return m;
}

// The box [0, size.x] x [0, size.y] x [0, size.z], an n[0] x n[1] x n[2] grid of quads on its
// faces split in two, outward. A box with a thin side (size.z below the disks' spacing, n[2] = 1)
// is a thin slab: its top and bottom are two sheets close together.
inline RawMesh BoxMesh(Point3 size, std::array<int, 3> n) {
  RawMesh m;
  std::map<std::array<int, 3>, int> ids;
  const double extent[3] = {size.x, size.y, size.z};
  auto id = [&](std::array<int, 3> g) {
    auto [it, inserted] = ids.try_emplace(g, static_cast<int>(m.vertices.size()));
    if (inserted) {
      m.vertices.push_back(
          {extent[0] * g[0] / n[0], extent[1] * g[1] / n[1], extent[2] * g[2] / n[2]});
    }
    return it->second;
  };
  for (int a = 0; a < 3; ++a) {
    const int u = (a + 1) % 3, v = (a + 2) % 3;  // u x v is +a
    for (const int side : {0, n[a]}) {
      for (int i = 0; i < n[u]; ++i) {
        for (int j = 0; j < n[v]; ++j) {
          std::array<int, 3> g[4];
          const int du[4] = {0, 1, 1, 0}, dv[4] = {0, 0, 1, 1};
          for (int k = 0; k < 4; ++k) {
            g[k][a] = side;
            g[k][u] = i + du[k];
            g[k][v] = j + dv[k];
          }
          int q[4];
          for (int k = 0; k < 4; ++k) q[k] = id(g[side == 0 ? 3 - k : k]);
          m.triangles.push_back({q[0], q[1], q[2]});
          m.triangles.push_back({q[0], q[2], q[3]});
        }
      }
    }
  }
  return m;
}

}  // namespace disktune

#endif  // DISKTUNE_TESTS_ENGINE_SURFACE_TEST_UTIL_H_

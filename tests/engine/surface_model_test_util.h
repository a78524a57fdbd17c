// The CGAL data models (issue 13, item 6) read for the engine tests: a model of libcgal-demo's
// data/meshes by file name, as a SurfaceMesh. Uses gtest (a missing model is a test failure), so
// it is apart from surface_test_util.h, which the benchmarks include too.
#ifndef DISKTUNE_TESTS_ENGINE_SURFACE_MODEL_TEST_UTIL_H_
#define DISKTUNE_TESTS_ENGINE_SURFACE_MODEL_TEST_UTIL_H_

#include <string>
#include <utility>

#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "client/mesh_reader.h"
#include "gtest/gtest.h"
#include "server/engine/domain/surface_mesh.h"
#include "tests/engine/surface_test_util.h"

namespace disktune {

// The model `name` (e.g. "elephant.off") from DISKTUNE_CGAL_MESHES_DIR, which the test target's
// disktune_cgal_models call fills. A model that cannot be read adds a failure and gives an
// icosphere instead, so that the test goes on and fails, instead of crashing.
inline SurfaceMesh ReadModel(const std::string& name) {
  const std::string path = absl::StrCat(DISKTUNE_CGAL_MESHES_DIR, "/", name);
  absl::StatusOr<cli::MeshData> data = cli::ReadMeshFile(path);
  if (!data.ok()) {
    ADD_FAILURE() << path << ": " << data.status()
                  << " (libcgal-demo's models: run deploy/install-deps.sh)";
    return MakeSurface(IcosphereMesh(1, 2));
  }
  RawMesh raw;
  for (size_t i = 0; i + 2 < data->coordinates.size(); i += 3) {
    raw.vertices.push_back(
        {data->coordinates[i], data->coordinates[i + 1], data->coordinates[i + 2]});
  }
  for (size_t i = 0; i + 2 < data->indices.size(); i += 3) {
    raw.triangles.push_back({data->indices[i], data->indices[i + 1], data->indices[i + 2]});
  }
  return MakeSurface(std::move(raw));
}

}  // namespace disktune

#endif  // DISKTUNE_TESTS_ENGINE_SURFACE_MODEL_TEST_UTIL_H_

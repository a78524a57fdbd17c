# The `disktune` command-line client over the generated stubs; the mesh writers and the pictures
# are plain C++ (the pictures through cairo), testable without gRPC.
find_package(CLI11 CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
add_library(disktune_mesh_export STATIC mesh_export.cc)
target_include_directories(disktune_mesh_export PUBLIC ${PROJECT_SOURCE_DIR})
add_library(disktune_render STATIC render.cc)
target_include_directories(disktune_render PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(disktune_render PUBLIC PkgConfig::CAIRO)
add_executable(disktune main.cc)
target_include_directories(disktune PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(disktune PRIVATE disktune_mesh_export disktune_render disktune_proto
                      gRPC::grpc++ CLI11::CLI11)

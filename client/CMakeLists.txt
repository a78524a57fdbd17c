# The `disktune` command-line client over the generated stubs; the mesh writers are plain C++.
find_package(CLI11 CONFIG REQUIRED)
add_library(disktune_mesh_export STATIC mesh_export.cc)
target_include_directories(disktune_mesh_export PUBLIC ${PROJECT_SOURCE_DIR})
add_executable(disktune main.cc)
target_include_directories(disktune PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(disktune PRIVATE disktune_mesh_export disktune_proto gRPC::grpc++
                      CLI11::CLI11)

# The `disktune` command-line client over the generated stubs. main.cc parses and dispatches; each
# subcommand is one file in commands/; the pieces they share are libraries, testable without a
# server (tests/client). The mesh writers and the pictures are plain C++ (the pictures through
# cairo); the WKT reading and the obtuse rule come from the engine's CGAL-free
# disktune_wkt and disktune_geometry (obtuse.h), the same code as the server's.
find_package(CLI11 CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
add_library(disktune_mesh_export STATIC mesh_export.cc)
target_include_directories(disktune_mesh_export PUBLIC ${PROJECT_SOURCE_DIR})
# Surface domains read from OFF, OBJ and PLY (the engine's caps through its header alone).
add_library(disktune_mesh_reader STATIC mesh_reader.cc)
target_include_directories(disktune_mesh_reader PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(disktune_mesh_reader PUBLIC absl::status absl::statusor absl::strings)
add_library(disktune_render STATIC render.cc)
target_include_directories(disktune_render PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(disktune_render PUBLIC disktune_wkt disktune_geometry PkgConfig::CAIRO)
# One home each: the connection, deadline and error printing; the StreamPoints and GetMesh
# readers; the CSV writer; the revision retry; argument and sizing reading; printing.
add_library(disktune_client_core STATIC
  analyze_call.cc
  args.cc
  connection.cc
  csv_writer.cc
  interrupt_watcher.cc
  mesh_stream.cc
  output.cc
  points_stream.cc
  revision_retry.cc
  sizing_spec.cc
  spinner.cc
)
target_include_directories(disktune_client_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(disktune_client_core PUBLIC disktune_proto gRPC::grpc++ CLI11::CLI11
                      Threads::Threads)
# The fibre RVE exports: the Gmsh geometry, the gmsh command (a separate program, so the client
# links no Gmsh), MSH reading and the Abaqus writer.
add_library(disktune_fibre_export STATIC fibre_rve.cc gmsh_mesh.cc abaqus_inp.cc fibre_export.cc)
target_include_directories(disktune_fibre_export PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(disktune_fibre_export PUBLIC disktune_client_core)
add_executable(disktune
  main.cc
  commands/analyze.cc
  commands/create.cc
  commands/delete.cc
  commands/export.cc
  commands/get.cc
  commands/health.cc
  commands/list.cc
  commands/mesh.cc
  commands/points.cc
  commands/render.cc
  commands/stats.cc
  commands/tune.cc
)
target_include_directories(disktune PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(disktune PRIVATE disktune_client_core disktune_mesh_export disktune_render
                      disktune_fibre_export disktune_mesh_reader)

# The Python workflow: stubs by grpc_tools and the RVE example (ctest).
add_subdirectory(python)

# End-to-end: the real disktuned on 127.0.0.1 port 0, driven by the real disktune binary.
# One file per feature; integration_test_util.h holds the shared scaffolding.
add_executable(integration_tests session_test.cc tune_test.cc mesh_render_test.cc
               server_lifecycle_test.cc cli_test.cc surface_test.cc)
# grpc++ only for the raw reflection call; everything else goes through the real binaries.
# disktune_proto only to parse the client's --json output back into messages.
# disktune_render for cairo, to read the rendered PNGs back.
target_link_libraries(integration_tests PRIVATE GTest::gtest GTest::gmock GTest::gtest_main
                      disktune_proto disktune_render gRPC::grpc++ Threads::Threads)
target_compile_definitions(integration_tests PRIVATE
  DISKTUNED_PATH="$<TARGET_FILE:disktuned>" DISKTUNE_PATH="$<TARGET_FILE:disktune>")
add_dependencies(integration_tests disktuned disktune)

# Surface models (issue 13) from Debian's libcgal-demo, extracted into the build folder at build
# time (tests/cgal_models.cmake): never committed, never downloaded.
include(${PROJECT_SOURCE_DIR}/tests/cgal_models.cmake)
disktune_cgal_models(integration_tests ${CMAKE_CURRENT_BINARY_DIR}/cgal_meshes elephant.off
                     homer.off elk.off)
gtest_discover_tests(integration_tests DISCOVERY_MODE PRE_TEST
                     PROPERTIES LABELS integration TIMEOUT 300)

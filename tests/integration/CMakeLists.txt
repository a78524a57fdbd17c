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

# Surface models (issue 13) from Debian's libcgal-demo, extracted from its data.tar.gz into the
# build folder at build time: never committed, never downloaded. Without the package the
# surface test fails and says to install it (deploy/install-deps.sh).
find_file(DISKTUNE_CGAL_DEMO_DATA data.tar.gz
          PATHS /usr/share/doc/libcgal-dev /usr/share/doc/libcgal-demo NO_DEFAULT_PATH)
set(cgal_meshes_dir ${CMAKE_CURRENT_BINARY_DIR}/cgal_meshes)
set(cgal_models elephant.off homer.off elk.off)
if(DISKTUNE_CGAL_DEMO_DATA)
  set(cgal_outputs "")
  set(cgal_members "")
  foreach(model ${cgal_models})
    list(APPEND cgal_outputs ${cgal_meshes_dir}/${model})
    list(APPEND cgal_members data/meshes/${model})
  endforeach()
  add_custom_command(
    OUTPUT ${cgal_outputs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${cgal_meshes_dir}/x
    COMMAND tar -xzf ${DISKTUNE_CGAL_DEMO_DATA} -C ${cgal_meshes_dir}/x ${cgal_members}
    COMMAND ${CMAKE_COMMAND} -E copy_directory ${cgal_meshes_dir}/x/data/meshes ${cgal_meshes_dir}
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${cgal_meshes_dir}/x
    DEPENDS ${DISKTUNE_CGAL_DEMO_DATA}
    COMMENT "Extracting the surface test models from libcgal-demo's data.tar.gz")
  add_custom_target(cgal_test_meshes DEPENDS ${cgal_outputs})
  add_dependencies(integration_tests cgal_test_meshes)
else()
  message(WARNING "libcgal-demo's data.tar.gz not found: the surface integration test will fail; "
                  "run deploy/install-deps.sh")
endif()
target_compile_definitions(integration_tests PRIVATE DISKTUNE_CGAL_MESHES_DIR="${cgal_meshes_dir}")
gtest_discover_tests(integration_tests DISCOVERY_MODE PRE_TEST
                     PROPERTIES LABELS integration TIMEOUT 300)

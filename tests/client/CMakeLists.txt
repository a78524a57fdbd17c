# The client's units, no server needed: the mesh writers, the pictures (with the server's obtuse
# rule and WKT reader), the CSV writer, the checks on a points stream, the revision retry and
# the session id each call carries for the proxy.
add_executable(client_tests
  csv_writer_test.cc
  mesh_export_test.cc
  mesh_reader_test.cc
  points_stream_test.cc
  render_test.cc
  revision_retry_test.cc
  session_routing_test.cc
)
target_link_libraries(client_tests PRIVATE disktune_client_core disktune_mesh_export
                      disktune_mesh_reader disktune_render GTest::gtest GTest::gmock GTest::gtest_main)
gtest_discover_tests(client_tests DISCOVERY_MODE PRE_TEST PROPERTIES LABELS client)

# The fibre RVE exports, meshed by the real gmsh command (skipped when it is not installed); the
# engine makes the tuned packing they export.
add_executable(fibre_export_tests fibre_export_test.cc)
target_link_libraries(fibre_export_tests PRIVATE disktune_fibre_export disktune_engine GTest::gtest
                      GTest::gtest_main)
gtest_discover_tests(fibre_export_tests DISCOVERY_MODE PRE_TEST PROPERTIES LABELS client)

# The Python workflow (client/python/rve_example.py) against the real disktuned.
if(DISKTUNE_PYTHON_CLIENT_STUB_DIR)
  add_test(NAME python_rve_example
    COMMAND ${DISKTUNE_PYTHON} ${PROJECT_SOURCE_DIR}/client/python/run_example_test.py
      --server $<TARGET_FILE:disktuned> --disktune $<TARGET_FILE:disktune>
      --stubs ${DISKTUNE_PYTHON_CLIENT_STUB_DIR})
  set_tests_properties(python_rve_example PROPERTIES LABELS client TIMEOUT 300)
endif()

# One binary for every engine test file (fewer links); ctest still sees each test.
file(GLOB ENGINE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
add_executable(engine_tests ${ENGINE_TEST_SOURCES})
target_link_libraries(engine_tests PRIVATE disktune_engine disktune_mesh_reader GTest::gtest_main
                      GTest::gmock)
# The surface tuner's tests read the elephant (issue 13).
include(${PROJECT_SOURCE_DIR}/tests/cgal_models.cmake)
disktune_cgal_models(engine_tests ${CMAKE_CURRENT_BINARY_DIR}/cgal_meshes elephant.off)
target_compile_definitions(engine_tests PRIVATE DISKTUNE_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
gtest_discover_tests(engine_tests DISCOVERY_MODE PRE_TEST PROPERTIES LABELS engine)

# The folders' include order (a lower folder never includes a higher one), checked on the tree.
add_test(NAME EngineLayering
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/engine_layering_test.py
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(EngineLayering PROPERTIES LABELS engine)

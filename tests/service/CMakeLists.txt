# Service tests: the handlers run in-process behind a real grpc::Server (in-process channel).
file(GLOB service_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
add_executable(service_tests ${service_test_sources})
target_link_libraries(service_tests PRIVATE disktune_service GTest::gtest GTest::gmock
                      GTest::gtest_main)
# pg_store_test.cc starts its own PostgreSQL (initdb, pg_ctl) in a temporary folder.
gtest_discover_tests(service_tests DISCOVERY_MODE PRE_TEST PROPERTIES LABELS service)

# Allocation failures forced through this binary's own operator new (a hook no other test sees).
add_executable(alloc_failure_tests alloc_failure/alloc_failure_test.cc)
target_link_libraries(alloc_failure_tests PRIVATE disktune_service GTest::gtest GTest::gmock
                      GTest::gtest_main)
gtest_discover_tests(alloc_failure_tests DISCOVERY_MODE PRE_TEST PROPERTIES LABELS service)
# The replacement operator delete frees what the replacement operator new took from malloc.
target_compile_options(alloc_failure_tests PRIVATE -Wno-mismatched-new-delete)
# api_documentation_test reads the API's comments.
target_compile_definitions(service_tests PRIVATE
                           DISKTUNE_PROTO_DIR="${PROJECT_SOURCE_DIR}/proto/disktune/v1")

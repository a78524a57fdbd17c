# Included by tests/CMakeLists.txt: builds tests/fuzz (its own project) with clang++ as an
# ExternalProject and registers one ctest test a target, label fuzz, each running
# DISKTUNE_FUZZ_SECONDS (default 20: about a minute in all) on its checked-in seed corpus.
option(DISKTUNE_BUILD_FUZZERS "Build the libFuzzer targets of tests/fuzz with clang++" ON)
set(DISKTUNE_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzzer runs under ctest")
find_program(DISKTUNE_CLANGXX NAMES clang++ clang++-14)
if(NOT DISKTUNE_BUILD_FUZZERS)
  return()
endif()
if(NOT DISKTUNE_CLANGXX)
  message(STATUS "fuzzers: no clang++ (deploy/install-deps.sh installs it); not built")
  return()
endif()
include(ExternalProject)
set(fuzz_dir ${CMAKE_CURRENT_BINARY_DIR}/fuzz)
ExternalProject_Add(disktune_fuzzers
  SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/fuzz
  BINARY_DIR ${fuzz_dir}
  CMAKE_ARGS -DCMAKE_CXX_COMPILER=${DISKTUNE_CLANGXX} -DCMAKE_BUILD_TYPE=
             -DDISKTUNE_SOURCE_DIR=${PROJECT_SOURCE_DIR}
             -DDISKTUNE_PROTO_GEN_DIR=${PROJECT_BINARY_DIR}/proto/gen
  INSTALL_COMMAND ""
  # The inner build is incremental; always ask it, so that engine edits reach the fuzzers.
  BUILD_ALWAYS ON
  DEPENDS disktune_proto)
foreach(name wkt_reader convert store_decoder)
  add_test(NAME fuzz_${name}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run_fuzzer.sh ${fuzz_dir}/${name}_fuzzer
            ${CMAKE_CURRENT_SOURCE_DIR}/fuzz ${name} ${DISKTUNE_FUZZ_SECONDS} -max_len=4096)
  set_tests_properties(fuzz_${name} PROPERTIES LABELS fuzz
                       TIMEOUT 120)
endforeach()

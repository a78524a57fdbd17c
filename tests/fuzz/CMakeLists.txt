# The libFuzzer targets, a CMake project of its own: libFuzzer needs clang (-fsanitize=fuzzer)
# and the main build uses g++, so tests/CMakeLists.txt builds this folder as an ExternalProject
# with clang++ (when it is installed), handing over the source root and the generated protos.
# Only the engine and service sources the targets reach are compiled here, instrumented, with
# ASan and UBSan; no CGAL. ctest runs each target briefly (run_fuzzer.sh, label fuzz).
#
# Targets (corpus/NAME holds the checked-in seeds, regressions/NAME the inputs of past crashes):
#   wkt_reader_fuzzer  ReadWkt, then Domain::Polygonal on what it accepts
#   convert_fuzzer     the conversion of CreateSession's domain and sizing and of a TuneRequest
#   store_decoder_fuzzer  the durable store's record decoder (DecodePackingChanges), the
#                      re-encoding of what it accepts and Packing::ApplyChanges on it
cmake_minimum_required(VERSION 3.22)
project(disktune_fuzzers LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT DISKTUNE_SOURCE_DIR OR NOT DISKTUNE_PROTO_GEN_DIR)
  message(FATAL_ERROR "give -DDISKTUNE_SOURCE_DIR=<repo> -DDISKTUNE_PROTO_GEN_DIR=<build>/proto/gen")
endif()
find_package(Threads REQUIRED)
find_package(absl CONFIG REQUIRED)
find_package(Protobuf REQUIRED)
find_package(ZLIB REQUIRED)

set(src ${DISKTUNE_SOURCE_DIR})
set(sanitizers -fsanitize=address,undefined -fno-sanitize-recover=undefined)

# The code under test: instrumented for coverage, not linked with libFuzzer's main.
add_library(fuzz_engine STATIC
  ${src}/server/engine/base/run_parts.cc
  ${src}/server/engine/geometry/background_grid.cc
  ${src}/server/engine/domain/domain.cc
  ${src}/server/engine/domain/sizing_function.cc
  ${src}/server/engine/domain/surface_mesh.cc
  ${src}/server/engine/domain/surface_sizing.cc
  ${src}/server/engine/domain/wkt_reader.cc
  ${src}/server/engine/packing/packing.cc
  ${src}/server/engine/packing/packing_changes.cc
  ${src}/server/engine/sampling/boundary_sampling.cc
  ${src}/server/engine/sampling/maximal_poisson_disk_sampling.cc
  ${src}/server/engine/sampling/peak_memory.cc
)
target_include_directories(fuzz_engine PUBLIC ${src})
target_compile_options(fuzz_engine PUBLIC -g -O1 -fsanitize=fuzzer-no-link ${sanitizers})
target_link_options(fuzz_engine PUBLIC ${sanitizers})
target_link_libraries(fuzz_engine PUBLIC absl::status absl::statusor absl::strings
                      absl::str_format absl::function_ref Threads::Threads)

# The generated messages are not ours to instrument.
add_library(fuzz_proto STATIC
  ${DISKTUNE_PROTO_GEN_DIR}/disktune/v1/packing.pb.cc
  ${DISKTUNE_PROTO_GEN_DIR}/disktune/v1/packing_service.pb.cc
)
target_include_directories(fuzz_proto PUBLIC ${DISKTUNE_PROTO_GEN_DIR})
target_compile_options(fuzz_proto PRIVATE -w -O1)
target_link_libraries(fuzz_proto PUBLIC protobuf::libprotobuf)

add_library(fuzz_service STATIC
  ${src}/server/service/convert.cc
  ${src}/server/service/status_util.cc
)
target_link_libraries(fuzz_service PUBLIC fuzz_engine fuzz_proto)

# The store's record format needs no protos (the store itself, SQLite, is not fuzzed here).
add_library(fuzz_store STATIC
  ${src}/server/service/stored_records.cc
)
target_link_libraries(fuzz_store PUBLIC fuzz_engine ZLIB::ZLIB)

foreach(target wkt_reader_fuzzer convert_fuzzer store_decoder_fuzzer)
  add_executable(${target} ${target}.cc)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(wkt_reader_fuzzer PRIVATE fuzz_engine)
target_link_libraries(convert_fuzzer PRIVATE fuzz_service)
target_link_libraries(store_decoder_fuzzer PRIVATE fuzz_store)

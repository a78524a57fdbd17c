cmake_minimum_required(VERSION 3.22)
project(disktune VERSION 0.1.0 DESCRIPTION "Maximal random disk packings with tunable density"
        LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DISKTUNE_BUILD_TESTS "Build the unit, service and integration tests" ON)
option(DISKTUNE_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)

find_package(Threads REQUIRED)
find_package(absl CONFIG REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
# CGAL is header-only here; only the few translation units that triangulate include it.
set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)
find_package(CGAL REQUIRED)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)

add_subdirectory(proto)
add_subdirectory(server/engine)
add_subdirectory(server/service)
add_subdirectory(client)

if(DISKTUNE_BUILD_TESTS OR DISKTUNE_BUILD_BENCHMARKS)
  enable_testing()
  add_subdirectory(tests)
endif()

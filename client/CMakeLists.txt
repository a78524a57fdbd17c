# The `disktune` command-line client: one translation unit over the generated stubs.
find_package(CLI11 CONFIG REQUIRED)
add_executable(disktune main.cc)
target_include_directories(disktune PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(disktune PRIVATE disktune_proto gRPC::grpc++ CLI11::CLI11)

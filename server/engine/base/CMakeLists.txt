# Run control, status macros, random streams, parallel parts.
add_library(disktune_base STATIC run_parts.cc)
target_include_directories(disktune_base PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(disktune_base PUBLIC absl::status absl::statusor absl::strings
                      absl::function_ref Threads::Threads)

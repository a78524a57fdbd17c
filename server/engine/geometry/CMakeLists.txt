# Value types, the background grid and the obtuse-triangle predicate (shared with the client).
add_library(disktune_geometry STATIC background_grid.cc geometry3.cc point_grid3.cc)
target_include_directories(disktune_geometry PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(disktune_geometry PUBLIC absl::status absl::statusor absl::strings
                      absl::flat_hash_map absl::hash)

# The WKT reader on its own, so that the client reads WKT by the server's rules without the rest.
add_library(disktune_wkt STATIC wkt_reader.cc)
target_include_directories(disktune_wkt PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(disktune_wkt PUBLIC disktune_geometry absl::status absl::statusor
                      absl::strings)

# Domains (torus, validated polygons) and sizing functions.
add_library(disktune_domain STATIC domain.cc sizing_function.cc surface_mesh.cc
                                   surface_sizing.cc)
target_link_libraries(disktune_domain PUBLIC disktune_wkt disktune_geometry disktune_base)

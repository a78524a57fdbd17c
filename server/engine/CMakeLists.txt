# The geometry library: plain C++20, no gRPC or protobuf. One library per folder, in the order of
# the data flow; a folder links (and includes) only the folders before it:
#   base -> geometry -> domain -> packing -> sampling -> phases -> tuning -> mesh, analysis
#   -> nonobtuse
# CGAL is confined to packing/packing_verifier.cc, mesh/delaunay_mesh.cc and
# nonobtuse/live_triangulation.cc, so that only they pay for its headers. tests/engine/engine_layering_test.py checks the include order.
add_subdirectory(base)
add_subdirectory(geometry)
add_subdirectory(domain)
add_subdirectory(packing)
add_subdirectory(sampling)
add_subdirectory(phases)
add_subdirectory(tuning)
add_subdirectory(mesh)
add_subdirectory(analysis)
add_subdirectory(nonobtuse)

# Everything, for the service, the tests and the benchmarks.
add_library(disktune_engine INTERFACE)
target_link_libraries(disktune_engine INTERFACE disktune_base disktune_geometry disktune_domain
                      disktune_packing disktune_sampling disktune_phases disktune_tuning
                      disktune_mesh disktune_analysis disktune_nonobtuse)

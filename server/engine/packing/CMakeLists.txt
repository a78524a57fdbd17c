# The packing, its stats and the verifier (CGAL's Delaunay triangulations).
add_library(disktune_packing STATIC packing.cc packing_changes.cc packing_verifier.cc
                                    surface_packing_verifier.cc restricted_voronoi.cc)
target_link_libraries(disktune_packing PUBLIC disktune_domain disktune_geometry disktune_base
                      PRIVATE CGAL::CGAL)

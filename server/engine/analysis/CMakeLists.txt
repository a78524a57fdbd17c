# Randomness and distance figures: radial distribution, spectrum, point-set distances, the
# reference comparison, and the fibre descriptors (which read the Delaunay mesh for the Voronoi
# cells).
add_library(disktune_analysis STATIC radial_distribution.cc spectral_analysis.cc
                                     point_set_distance.cc
                                     reference_comparison.cc
                                     fibre_descriptors.cc)
target_link_libraries(disktune_analysis PUBLIC disktune_packing disktune_mesh)

# Randomness and distance figures: radial distribution, spectrum, point-set distances (planar and
# 3D), the reference comparison (planar and surface), g(r) and the local psi6 on surfaces, and the
# fibre descriptors (which read the Delaunay mesh for the Voronoi cells).
add_library(disktune_analysis STATIC radial_distribution.cc spectral_analysis.cc
                                     point_set_distance.cc
                                     point_set_distance3.cc surface_analysis.cc
                                     reference_comparison.cc
                                     fibre_descriptors.cc)
target_link_libraries(disktune_analysis PUBLIC disktune_packing disktune_mesh)

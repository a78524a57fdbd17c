# Randomness and distance figures: radial distribution, spectrum, point-set distances.
add_library(disktune_analysis STATIC radial_distribution.cc spectral_analysis.cc
                                     point_set_distance.cc
                                     reference_comparison.cc)
target_link_libraries(disktune_analysis PUBLIC disktune_packing)

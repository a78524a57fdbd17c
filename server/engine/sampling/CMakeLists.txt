# Maximal Poisson-disk sampling, boundary sampling, the memory estimate of a create, and the
# reference fibre arrangements (lattices, RSA).
add_library(disktune_sampling STATIC maximal_poisson_disk_sampling.cc boundary_sampling.cc
                                     peak_memory.cc fibre_references.cc surface_mps.cc)
target_link_libraries(disktune_sampling PUBLIC disktune_packing)

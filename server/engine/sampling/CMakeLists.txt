# Maximal Poisson-disk sampling, boundary sampling and the memory estimate of a create.
add_library(disktune_sampling STATIC maximal_poisson_disk_sampling.cc boundary_sampling.cc
                                     peak_memory.cc)
target_link_libraries(disktune_sampling PUBLIC disktune_packing)

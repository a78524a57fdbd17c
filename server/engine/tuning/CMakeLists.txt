# The phase interface and factory, tiled runs, the density tuner with its policy, and the fibre
# reading of densities (Vf).
add_library(disktune_tuning STATIC tuning_phase.cc tiled_phase_runner.cc density_tuner.cc
                                   fibre_parameters.cc)
target_link_libraries(disktune_tuning PUBLIC disktune_phases)

# The phase interface and factory, tiled runs and the density tuner with its policy.
add_library(disktune_tuning STATIC tuning_phase.cc tiled_phase_runner.cc density_tuner.cc)
target_link_libraries(disktune_tuning PUBLIC disktune_phases)

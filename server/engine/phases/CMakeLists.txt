# Voids and the six tuning phases of the paper (sections 2, 3 and 5).
add_library(disktune_phases STATIC
  void_corners.cc
  inject_void_diameter.cc
  inject_neighbor_repeller.cc
  inject_crystal_growth.cc
  eject_void_diameter.cc
  eject_neighbor_attractor.cc
  eject_crystal_growth.cc
)
target_link_libraries(disktune_phases PUBLIC disktune_packing)

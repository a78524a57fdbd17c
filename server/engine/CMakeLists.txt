# The geometry library: plain C++20, no gRPC or protobuf. CGAL is confined to the .cc files
# listed under CGAL_SOURCES so that only they pay for its headers.
set(CGAL_SOURCES
  delaunay_mesh.cc
  packing_verifier.cc
)
add_library(disktune_engine STATIC
  background_grid.cc
  boundary_sampling.cc
  density_tuner.cc
  domain.cc
  eject_crystal_growth.cc
  eject_neighbor_attractor.cc
  eject_void_diameter.cc
  inject_crystal_growth.cc
  inject_neighbor_repeller.cc
  inject_void_diameter.cc
  maximal_poisson_disk_sampling.cc
  mesh_quality.cc
  packing.cc
  peak_memory.cc
  point_set_distance.cc
  radial_distribution.cc
  run_parts.cc
  sizing_function.cc
  spectral_analysis.cc
  tiled_phase_runner.cc
  tuning_phase.cc
  void_corners.cc
  wkt_reader.cc
  ${CGAL_SOURCES}
)
target_include_directories(disktune_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(disktune_engine PUBLIC absl::status absl::statusor absl::strings absl::function_ref
                      Threads::Threads
                      PRIVATE CGAL::CGAL)

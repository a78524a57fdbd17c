# Non-obtuse tuning (paper section 6.1): the live mesh (CGAL, in live_triangulation.cc only), the
# three repair operations and the tuner, and the tuner on surfaces (no CGAL). Above the phases and
# the meshes it uses.
add_library(disktune_nonobtuse STATIC live_triangulation.cc obtuse_repair.cc non_obtuse_tuner.cc
                                      sharp_corners.cc forced_subsegments.cc surface_tuning.cc)
target_link_libraries(disktune_nonobtuse PUBLIC disktune_tuning disktune_mesh PRIVATE CGAL::CGAL absl::flat_hash_set)

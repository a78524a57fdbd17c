# Delaunay meshes of packings (CGAL's periodic and constrained triangulations) and their quality.
add_library(disktune_mesh STATIC delaunay_mesh.cc mesh_quality.cc restricted_delaunay_mesh.cc)
target_link_libraries(disktune_mesh PUBLIC disktune_sampling PRIVATE CGAL::CGAL)

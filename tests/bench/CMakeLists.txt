# Google Benchmark programs. Run them from a Release build, e.g.
#   build/tests/bench/mps_bench --benchmark_counters_tabular=true
find_package(benchmark REQUIRED)

add_executable(mps_bench mps_bench.cc)
target_link_libraries(mps_bench PRIVATE disktune_engine benchmark::benchmark)
target_compile_definitions(mps_bench PRIVATE DISKTUNE_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")

add_executable(verify_bench verify_bench.cc)
target_link_libraries(verify_bench PRIVATE disktune_engine benchmark::benchmark)
target_compile_definitions(verify_bench PRIVATE DISKTUNE_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")

# StreamPoints over loopback TCP against the real service, started in-process.
add_executable(stream_bench stream_bench.cc)
target_link_libraries(stream_bench PRIVATE disktune_service benchmark::benchmark)

add_executable(tune_bench tune_bench.cc)
target_link_libraries(tune_bench PRIVATE disktune_engine benchmark::benchmark)

# Not a Google Benchmark: prints the issue-3 figure tables and writes the convergence CSV.
add_executable(tuning_figures tuning_figures.cc)
target_link_libraries(tuning_figures PRIVATE disktune_engine)

add_executable(mesh_bench mesh_bench.cc)
target_link_libraries(mesh_bench PRIVATE disktune_engine benchmark::benchmark)

# Analysis of 10^5 disks: periodogram at Analyze's default frequency, psi6, g(r).
add_executable(analysis_bench analysis_bench.cc)
target_link_libraries(analysis_bench PRIVATE disktune_service benchmark::benchmark)

# A Tune with 0 or 8 concurrent GetStats / StreamPoints readers, through the in-process service.
add_executable(tune_readers_bench tune_readers_bench.cc)
target_link_libraries(tune_readers_bench PRIVATE disktune_service benchmark::benchmark)

# Jagged polygon boundaries (issue 9 item 2): sawtooth polygons of 10^3 to 10^6 vertices, each
# paired with a baseline shape of the same vertex count and radius.
add_executable(polygon_bench polygon_bench.cc)
target_link_libraries(polygon_bench PRIVATE disktune_engine benchmark::benchmark)

# Issue 12: the durable store's cost, a 10^6-disk create and Tune with the in-memory store and
# with SQLite (--fsync normal and always), alternating in one run.
add_executable(durable_store_bench durable_store_bench.cc)
target_link_libraries(durable_store_bench PRIVATE disktune_service benchmark::benchmark)

# Not a Google Benchmark: the density range the tuner reaches for variable sizing (issue 11).
add_executable(variable_density_range variable_density_range.cc)
target_link_libraries(variable_density_range PRIVATE disktune_engine)
# Not a Google Benchmark: issue 11's Table 3 for non-obtuse tuning, one row per case and seed.
add_executable(nonobtuse_figures nonobtuse_figures.cc)
target_link_libraries(nonobtuse_figures PRIVATE disktune_engine)
target_compile_definitions(nonobtuse_figures PRIVATE DISKTUNE_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")

# Non-obtuse tuning of 10^4 to 10^6 torus disks, with one mesh of the same MPS as the baseline.
add_executable(nonobtuse_bench nonobtuse_bench.cc)
target_link_libraries(nonobtuse_bench PRIVATE disktune_engine benchmark::benchmark)

# Not a Google Benchmark: issue 14's tables (fibre RVEs against lattices and RSA) and plots.
add_executable(fibre_figures fibre_figures.cc)
target_link_libraries(fibre_figures PRIVATE disktune_engine disktune_render)

# Issue 13: surface MPS, its verification and its restricted Delaunay mesh (~10^4 disks on an
# icosphere) beside the planar sampler's time for the same disk count.
add_executable(surface_mps_bench surface_mps_bench.cc)
target_link_libraries(surface_mps_bench PRIVATE disktune_engine benchmark::benchmark)

# Issue 13: GetMesh's reference comparison and Analyze's g(r) and local psi6 on a sphere (10^4
# and 10^5 disks).
add_executable(surface_analysis_bench surface_analysis_bench.cc)
target_link_libraries(surface_analysis_bench PRIVATE disktune_engine benchmark::benchmark)

# Not a Google Benchmark: issue 13's Table 3 columns (uniform sizing) for the CGAL models, MPS
# then non-obtuse tuning on each surface.
add_executable(surface_figures surface_figures.cc)
target_link_libraries(surface_figures PRIVATE disktune_engine disktune_mesh_reader)
include(${PROJECT_SOURCE_DIR}/tests/cgal_models.cmake)
disktune_cgal_models(surface_figures ${CMAKE_CURRENT_BINARY_DIR}/cgal_meshes elephant.off
                     bunny00.off elk.off homer.off eight.off camel.off cow.off)

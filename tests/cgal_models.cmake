# Surface models (issue 13) from Debian's libcgal-demo, extracted from its data.tar.gz into a
# build folder at build time: never committed, never downloaded. Without the package the tests
# that read them fail and say to install it (deploy/install-deps.sh).
find_file(DISKTUNE_CGAL_DEMO_DATA data.tar.gz
          PATHS /usr/share/doc/libcgal-dev /usr/share/doc/libcgal-demo NO_DEFAULT_PATH)

# disktune_cgal_models(TARGET DIR MODEL...): TARGET depends on MODEL... (file names under
# data/meshes/) extracted into DIR, and gets DISKTUNE_CGAL_MESHES_DIR="DIR".
function(disktune_cgal_models target dir)
  target_compile_definitions(${target} PRIVATE DISKTUNE_CGAL_MESHES_DIR="${dir}")
  if(NOT DISKTUNE_CGAL_DEMO_DATA)
    message(WARNING "libcgal-demo's data.tar.gz not found: ${target} will not find its models; "
                    "run deploy/install-deps.sh")
    return()
  endif()
  set(outputs "")
  set(members "")
  foreach(model ${ARGN})
    list(APPEND outputs ${dir}/${model})
    list(APPEND members data/meshes/${model})
  endforeach()
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${dir}/x
    COMMAND tar -xzf ${DISKTUNE_CGAL_DEMO_DATA} -C ${dir}/x ${members}
    COMMAND ${CMAKE_COMMAND} -E copy_directory ${dir}/x/data/meshes ${dir}
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${dir}/x
    DEPENDS ${DISKTUNE_CGAL_DEMO_DATA}
    COMMENT "Extracting ${target}'s surface models from libcgal-demo's data.tar.gz")
  add_custom_target(${target}_cgal_models DEPENDS ${outputs})
  add_dependencies(${target} ${target}_cgal_models)
endfunction()

# The Python workflow (client/python): stubs generated from proto/disktune/v1 at build time by
# grpc_tools and protoc (gen_stubs.py says why both) into the build folder (never checked in);
# tests/client runs the RVE example against the real disktuned. Debian's interpreter, explicitly:
# python3-grpcio and python3-grpc-tools install into it (deploy/install-deps.sh).
set(DISKTUNE_PYTHON /usr/bin/python3 CACHE FILEPATH
    "Python interpreter with grpcio and grpc_tools for the Python client")
execute_process(
  COMMAND ${DISKTUNE_PYTHON} -c "import grpc, grpc_tools.protoc"
  RESULT_VARIABLE py_ok OUTPUT_QUIET ERROR_QUIET)
if(NOT py_ok EQUAL 0)
  message(STATUS "client/python: ${DISKTUNE_PYTHON} lacks grpcio/grpc_tools "
                 "(run deploy/install-deps.sh); no Python stubs, no example test")
  return()
endif()

set(py_protos disktune/v1/packing.proto disktune/v1/packing_service.proto)
set(py_gen ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${py_gen})
set(py_outputs)
set(py_inputs)
foreach(proto ${py_protos})
  get_filename_component(dir ${proto} DIRECTORY)
  get_filename_component(stem ${proto} NAME_WE)
  list(APPEND py_outputs ${py_gen}/${dir}/${stem}_pb2.py ${py_gen}/${dir}/${stem}_pb2_grpc.py)
  list(APPEND py_inputs ${PROJECT_SOURCE_DIR}/proto/${proto})
endforeach()
add_custom_command(
  OUTPUT ${py_outputs}
  COMMAND ${DISKTUNE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/gen_stubs.py
          --protoc $<TARGET_FILE:protobuf::protoc> --proto-dir ${PROJECT_SOURCE_DIR}/proto
          --out ${py_gen} ${py_protos}
  DEPENDS ${py_inputs} ${CMAKE_CURRENT_SOURCE_DIR}/gen_stubs.py
  COMMENT "grpc_tools.protoc: Python stubs for client/python")
add_custom_target(disktune_python_stubs ALL DEPENDS ${py_outputs})

# tests/client registers the example's test (ctest's enable_testing comes after client/).
set(DISKTUNE_PYTHON_CLIENT_STUB_DIR ${py_gen} CACHE INTERNAL "client/python's generated stubs")

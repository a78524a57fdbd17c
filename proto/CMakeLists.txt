# Generates C++ for the API (disktune.v1) and for grpc.health.v1, which Debian's gRPC does not
# ship as a .proto: the client needs its stub for `disktune health`.
set(DISKTUNE_PROTOS
  disktune/v1/packing.proto
  disktune/v1/packing_service.proto
  grpc/health/v1/health.proto
)

set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${gen_dir})
set(gen_srcs)
foreach(proto ${DISKTUNE_PROTOS})
  get_filename_component(dir ${proto} DIRECTORY)
  get_filename_component(stem ${proto} NAME_WE)
  set(out ${gen_dir}/${dir}/${stem}.pb.cc ${gen_dir}/${dir}/${stem}.pb.h
          ${gen_dir}/${dir}/${stem}.grpc.pb.cc ${gen_dir}/${dir}/${stem}.grpc.pb.h)
  add_custom_command(
    OUTPUT ${out}
    COMMAND protobuf::protoc
      --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
      --cpp_out=${gen_dir} --grpc_out=${gen_dir}
      --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
      ${CMAKE_CURRENT_SOURCE_DIR}/${proto}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${proto}
    COMMENT "protoc ${proto}")
  list(APPEND gen_srcs ${out})
endforeach()

add_library(disktune_proto STATIC ${gen_srcs})
target_include_directories(disktune_proto PUBLIC ${gen_dir})
target_link_libraries(disktune_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
# Generated code is not ours to warn about.
target_compile_options(disktune_proto PRIVATE -w)

# Python stubs for the black-box tests (tests/blackbox), from the same protos with Debian's
# grpc_python_plugin (protobuf-compiler-grpc). Only generated into the build folder; the C++
# targets above do not depend on them.
if(DISKTUNE_BUILD_TESTS)
  find_program(DISKTUNE_GRPC_PYTHON_PLUGIN grpc_python_plugin)
endif()
if(DISKTUNE_BUILD_TESTS AND DISKTUNE_GRPC_PYTHON_PLUGIN)
  set(py_gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen_py)
  file(MAKE_DIRECTORY ${py_gen_dir})
  set(py_gen_srcs)
  foreach(proto ${DISKTUNE_PROTOS})
    get_filename_component(dir ${proto} DIRECTORY)
    get_filename_component(stem ${proto} NAME_WE)
    set(out ${py_gen_dir}/${dir}/${stem}_pb2.py ${py_gen_dir}/${dir}/${stem}_pb2_grpc.py)
    add_custom_command(
      OUTPUT ${out}
      COMMAND protobuf::protoc
        --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
        --python_out=${py_gen_dir} --grpc_python_out=${py_gen_dir}
        --plugin=protoc-gen-grpc_python=${DISKTUNE_GRPC_PYTHON_PLUGIN}
        ${CMAKE_CURRENT_SOURCE_DIR}/${proto}
      DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${proto}
      COMMENT "protoc (Python) ${proto}")
    list(APPEND py_gen_srcs ${out})
  endforeach()
  add_custom_target(disktune_proto_python ALL DEPENDS ${py_gen_srcs})
  set(DISKTUNE_PYTHON_STUB_DIR ${py_gen_dir} PARENT_SCOPE)
elseif(DISKTUNE_BUILD_TESTS)
  message(STATUS "grpc_python_plugin not found: no Python stubs, no black-box tests")
endif()

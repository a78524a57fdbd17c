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

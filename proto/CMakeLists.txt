# Generates footfall::proto (messages + gRPC stubs) from proto/footfall/v1/*.proto.
set(_proto_files types level placement)
set(_out "${CMAKE_CURRENT_BINARY_DIR}")
set(_srcs)
foreach(name IN LISTS _proto_files)
  set(_in "${CMAKE_CURRENT_SOURCE_DIR}/footfall/v1/${name}.proto")
  set(_gen "${_out}/footfall/v1/${name}.pb.cc" "${_out}/footfall/v1/${name}.pb.h"
           "${_out}/footfall/v1/${name}.grpc.pb.cc" "${_out}/footfall/v1/${name}.grpc.pb.h")
  add_custom_command(
    OUTPUT ${_gen}
    COMMAND protobuf::protoc ARGS --proto_path=${CMAKE_CURRENT_SOURCE_DIR} --cpp_out=${_out}
            --grpc_out=${_out} --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
            ${_in}
    DEPENDS ${_in} protobuf::protoc gRPC::grpc_cpp_plugin
    COMMENT "protoc footfall/v1/${name}.proto")
  list(APPEND _srcs ${_gen})
endforeach()
add_library(footfall_proto STATIC ${_srcs})
add_library(footfall::proto ALIAS footfall_proto)
set_target_properties(footfall_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(footfall_proto PUBLIC $<BUILD_INTERFACE:${_out}>)
target_link_libraries(footfall_proto PUBLIC gRPC::grpc++ protobuf::libprotobuf)

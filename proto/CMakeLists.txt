# Generates the protobuf + gRPC code of proto/**.proto.
#   footfall::proto          footfall/v1 (the API)
#   footfall::grpc_std_proto grpc.health.v1 + grpc.reflection.v1alpha client stubs (tools, tests
#                            of the server binary; never linked together with grpc++_reflection)
function(footfall_proto_library target)
  set(_out "${CMAKE_CURRENT_BINARY_DIR}")
  set(_srcs)
  foreach(rel IN LISTS ARGN)
    set(_in "${CMAKE_CURRENT_SOURCE_DIR}/${rel}.proto")
    set(_gen "${_out}/${rel}.pb.cc" "${_out}/${rel}.pb.h" "${_out}/${rel}.grpc.pb.cc"
             "${_out}/${rel}.grpc.pb.h")
    add_custom_command(
      OUTPUT ${_gen}
      COMMAND protobuf::protoc ARGS --proto_path=${CMAKE_CURRENT_SOURCE_DIR} --cpp_out=${_out}
              --grpc_out=${_out} --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
              ${_in}
      DEPENDS ${_in} protobuf::protoc gRPC::grpc_cpp_plugin
      COMMENT "protoc ${rel}.proto")
    list(APPEND _srcs ${_gen})
  endforeach()
  add_library(${target} STATIC ${_srcs})
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${_out}>)
  target_link_libraries(${target} PUBLIC gRPC::grpc++ protobuf::libprotobuf)
endfunction()

footfall_proto_library(footfall_proto footfall/v1/types footfall/v1/level footfall/v1/placement)
add_library(footfall::proto ALIAS footfall_proto)
footfall_proto_library(footfall_grpc_std_proto grpc/health/v1/health
                       grpc/reflection/v1alpha/reflection)
add_library(footfall::grpc_std_proto ALIAS footfall_grpc_std_proto)

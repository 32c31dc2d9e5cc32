# footfall::service: gRPC adapters only (proto <-> core in proto_convert, status in status_map).
add_library(footfall_service STATIC
  proto_convert.cc
  status_map.cc
  level_service.cc
  placement_service.cc
  server.cc
  session.cc
  worker_pool.cc
  frame_solver.cc
  token_auth.cc
  transport_security.cc
  service_metrics.cc
  frame_feed.cc
)
add_library(footfall::service ALIAS footfall_service)
footfall_warnings(footfall_service)
target_include_directories(footfall_service PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(footfall_service PUBLIC footfall::level footfall::core footfall::proto
                      gRPC::grpc++ gRPC::grpc++_reflection fmt::fmt PRIVATE spdlog::spdlog
                      absl::synchronization OpenSSL::Crypto)

# footfall::client: the engine-side library (issue 4). Never links Embree.

# footfall-cli: a shell client for the server (health of a deployment, quick manual calls).
add_executable(footfall-cli tools/cli_main.cc)
footfall_warnings(footfall-cli)
target_link_libraries(footfall-cli PRIVATE footfall::proto footfall::grpc_std_proto CLI11::CLI11)

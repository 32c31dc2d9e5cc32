# Service tests start a real server on port 0 and talk to it through real stubs with deadlines.
footfall_add_test(footfall_service_tests
  SOURCES level_service_test.cc placement_test.cc placement_demo_test.cc stream_test.cc
    worker_pool_test.cc hardening_test.cc moving_ground_test.cc service_metrics_test.cc
  LIBS footfall::service
  LABELS service)
footfall_add_test(footfall_server_binary_tests
  SOURCES server_binary_test.cc
  LIBS footfall::proto footfall::grpc_std_proto
  LABELS service)
add_dependencies(footfall_server_binary_tests footfall-server)
# The door: TLS, tokens, reflection, listen addresses (certificates from the openssl CLI at test
# time), the stream limits and the level limits.
footfall_add_test(footfall_security_tests
  SOURCES security_test.cc stream_limits_test.cc level_limits_test.cc
  LIBS footfall::service
  LABELS service)

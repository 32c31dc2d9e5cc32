# End-to-end tests: engine loops through the client library against real servers on real ports
# (footfall-server processes, killable; an in-process server where its stream count is checked).
footfall_add_test(footfall_e2e_tests
  SOURCES session_e2e_test.cc concurrency_test.cc backpressure_test.cc engine_slope_test.cc
          demo_test.cc
  LIBS footfall::client
  LABELS client)
add_dependencies(footfall_e2e_tests footfall-server footfall-demo)

# Moving ground (issue 14): the elevator, turntable, walkway and rolling deck scenarios and their
# targets (slide p95 < 1 cm relative to the part, no penetration > 1 cm, float < 1%), and the
# engine frames' part transforms and ground velocities.
footfall_add_test(footfall_moving_ground_tests
  SOURCES moving_ground_e2e_test.cc
  LIBS footfall::client
  LABELS client replay)
add_dependencies(footfall_moving_ground_tests footfall-server)

# The fault tests embed a server in the same process: they link the static build of the client
# (the shared one carries its own copy of the generated protos).
footfall_add_test(footfall_e2e_fault_tests
  SOURCES fault_test.cc
  LIBS footfall_client_static footfall::service
  LABELS client)
add_dependencies(footfall_e2e_fault_tests footfall-server footfall-demo)

# A client that starts an upload and never finishes it, killed by the fault tests mid-upload.
add_executable(footfall-test-upload-child upload_child_main.cc)
footfall_warnings(footfall-test-upload-child)
target_link_libraries(footfall-test-upload-child PRIVATE footfall::proto gRPC::grpc++)
add_dependencies(footfall_e2e_fault_tests footfall-test-upload-child)

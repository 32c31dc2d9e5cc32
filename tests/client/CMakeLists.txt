# Client tests: the library through its public API (the installed shared library), its internals
# through the static build of the same objects, and real footfall-server processes on real ports.
footfall_add_test(footfall_client_engine_frame_tests
  SOURCES engine_frame_test.cc
  LIBS footfall::client
  LABELS client)

footfall_add_test(footfall_client_internals_tests
  SOURCES session_internals_test.cc
  LIBS footfall_client_static
  LABELS client)

# A C program on the C ABI, compiled as C99 (not C++), linked against the shared library only.
add_executable(footfall_c_abi_smoke c_abi_smoke.c)
footfall_warnings(footfall_c_abi_smoke)
set_target_properties(footfall_c_abi_smoke PROPERTIES
  C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF LINKER_LANGUAGE C)
target_link_libraries(footfall_c_abi_smoke PRIVATE footfall::client m)

# Every solver setting of the C ABI reaching the server, as the field it names.
add_executable(footfall_c_abi_settings c_abi_settings.c)
footfall_warnings(footfall_c_abi_settings)
set_target_properties(footfall_c_abi_settings PROPERTIES
  C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF LINKER_LANGUAGE C)
target_link_libraries(footfall_c_abi_settings PRIVATE footfall::client m)

footfall_add_test(footfall_client_tests
  SOURCES client_test.cc c_abi_test.cc
  LIBS footfall::client
  LABELS client)
add_dependencies(footfall_client_tests footfall-server footfall_c_abi_smoke
                 footfall_c_abi_settings)

# The client library and the C ABI over mutual TLS with bearer tokens (openssl-made certificates).
footfall_add_test(footfall_client_security_tests
  SOURCES client_security_test.cc
  LIBS footfall::client
  LABELS client)
add_dependencies(footfall_client_security_tests footfall-server footfall_c_abi_smoke footfall-cli)

# find_package(footfall) from a project outside the tree, against a client-only install.
add_test(NAME footfall_client_find_package
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR}
          -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/find_package_smoke
          -DGENERATOR=${CMAKE_GENERATOR}
          # The consumer is built by the same compilers and, in a sanitizer build, with the same
          # sanitizers: an ASan-built library needs the ASan runtime in the program that links it.
          -DC_COMPILER=${CMAKE_C_COMPILER} -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
          "-DSANITIZE_FLAGS=${FOOTFALL_SANITIZE_FLAGS}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/find_package_smoke.cmake)
set_tests_properties(footfall_client_find_package PROPERTIES LABELS client TIMEOUT 120)

# client/examples/unreal_anim_instance: an Unreal AnimInstance's steps (cm, Z up) on a real server.
footfall_add_test(footfall_unreal_example_tests
  SOURCES unreal_example_test.cc
  LIBS footfall_unreal_example
  LABELS client)
add_dependencies(footfall_unreal_example_tests footfall-server)

# The bindings over the proto: the Python package (label python), the Blender add-on (blender).
add_subdirectory(python)
add_subdirectory(blender)

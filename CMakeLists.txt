cmake_minimum_required(VERSION 3.25)
project(footfall VERSION 0.1.0 LANGUAGES C CXX)

# Foot placement as a service. Rings (each a target, each depends only on the rings inside it):
#   footfall::core     server/core     pure math, GLM only
#   footfall::level    server/level    Embree scenes, loaders, LevelStore
#   footfall::proto    proto/          generated protobuf + gRPC code
#   footfall::service  server/service  gRPC adapters
#   footfall::client   client/         the engine-side library (never links Embree)

option(FOOTFALL_BUILD_TESTS "Build the test suite" ON)
option(FOOTFALL_BUILD_TOOLS "Build benchmark, load and replay tools" ON)
# libFuzzer targets in tests/fuzz (clang only): the whole project is then built with
# -fsanitize=address,undefined and fuzzer coverage instrumentation, so use a build dir of its own.
option(FOOTFALL_FUZZ "Build the libFuzzer targets (clang only; its own build dir)" OFF)
# A sanitizer build (its own build dir, as CI's build-asan and build-tsan): "address" is ASan +
# UBSan (undefined behaviour stops the test), "thread" is TSan. Empty: none.
set(FOOTFALL_SANITIZE "" CACHE STRING "Sanitizers: address (ASan + UBSan), thread (TSan) or empty")
set_property(CACHE FOOTFALL_SANITIZE PROPERTY STRINGS "" address thread)
set(FOOTFALL_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data"
    CACHE PATH "Real levels and motion capture used by tests (absent: those tests are skipped)")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")

find_package(Threads REQUIRED)
find_package(glm REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(Protobuf REQUIRED)
find_package(embree 3 CONFIG REQUIRED)
find_package(TinyGLTF CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)
find_package(spdlog CONFIG REQUIRED)
find_package(OpenSSL REQUIRED)  # libcrypto: SHA-256 and constant-time compare of tokens

if(FOOTFALL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "FOOTFALL_FUZZ needs clang (libFuzzer), but CMAKE_CXX_COMPILER is "
                        "${CMAKE_CXX_COMPILER_ID}: configure a separate build dir with "
                        "CC=clang CXX=clang++ (or scripts/fuzz.sh)")
  endif()
  # Every library gets coverage instrumentation and the sanitizers; only tests/fuzz links the
  # libFuzzer main (-fsanitize=fuzzer).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  add_library(footfall_fuzz_tinygltf STATIC tests/fuzz/tinygltf_impl.cc)
  target_link_libraries(footfall_fuzz_tinygltf PUBLIC nlohmann_json::nlohmann_json)
endif()

if(FOOTFALL_SANITIZE STREQUAL "address")
  set(FOOTFALL_SANITIZE_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined)
elseif(FOOTFALL_SANITIZE STREQUAL "thread")
  set(FOOTFALL_SANITIZE_FLAGS -fsanitize=thread)
elseif(NOT FOOTFALL_SANITIZE STREQUAL "")
  message(FATAL_ERROR "FOOTFALL_SANITIZE must be address, thread or empty, not ${FOOTFALL_SANITIZE}")
endif()
if(FOOTFALL_SANITIZE_FLAGS)
  if(FOOTFALL_FUZZ)
    message(FATAL_ERROR "FOOTFALL_FUZZ already builds with ASan + UBSan: leave FOOTFALL_SANITIZE empty")
  endif()
  add_compile_options(${FOOTFALL_SANITIZE_FLAGS} -fno-omit-frame-pointer)
  add_link_options(${FOOTFALL_SANITIZE_FLAGS})
endif()

# Our own code: warnings as errors. Generated code is compiled without -Werror.
function(footfall_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror
                                           -Wno-missing-field-initializers)
endfunction()

add_subdirectory(proto)
add_subdirectory(server)
add_subdirectory(client)
# Bindings over the proto: the Python package (build/python/footfall), the Blender add-on (zip).
add_subdirectory(client/python)
add_subdirectory(client/blender)
if(FOOTFALL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FOOTFALL_FUZZ)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()

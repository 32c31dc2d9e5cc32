# footfall::client: the engine-side library (issue 4). Never links Embree.
#
# A SHARED library with hidden visibility: it exports only what is marked FOOTFALL_API (the C++
# API of include/footfall/*.h and the C ABI of footfall.h). gRPC, protobuf and the generated
# footfall protos are linked PRIVATE and their symbols are kept out of the export table
# (--exclude-libs), so an engine links libfootfall_client alone and never sees gRPC.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(_footfall_client_sources
  src/client.cc
  src/engine_frame.cc
  src/footfall_c.cc
  src/proto_convert.cc
  src/session.cc
  src/session_internals.cc
)

# Compiled once, linked twice: into the shared library and into a static one for tests that
# also embed the server (two copies of the generated protos in one process would collide in
# protobuf's descriptor pool) or look at the internals.
add_library(footfall_client_objects OBJECT ${_footfall_client_sources})
footfall_warnings(footfall_client_objects)
set_target_properties(footfall_client_objects PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
target_compile_definitions(footfall_client_objects PRIVATE FOOTFALL_CLIENT_BUILD)
target_include_directories(footfall_client_objects
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(footfall_client_objects PRIVATE footfall::proto fmt::fmt)

add_library(footfall_client SHARED $<TARGET_OBJECTS:footfall_client_objects>)
add_library(footfall::client ALIAS footfall_client)
target_include_directories(footfall_client PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(footfall_client PUBLIC cxx_std_20)
target_link_libraries(footfall_client PRIVATE footfall::proto fmt::fmt Threads::Threads)
target_link_options(footfall_client PRIVATE -Wl,--exclude-libs,ALL -Wl,--no-undefined)
set_target_properties(footfall_client PROPERTIES
  EXPORT_NAME client
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR})

add_library(footfall_client_static STATIC $<TARGET_OBJECTS:footfall_client_objects>)
target_include_directories(footfall_client_static PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR})
target_link_libraries(footfall_client_static PUBLIC footfall::proto fmt::fmt Threads::Threads)

# footfall-cli: a shell client for the server (health of a deployment, quick manual calls).
add_executable(footfall-cli tools/cli_main.cc)
footfall_warnings(footfall-cli)
target_link_libraries(footfall-cli PRIVATE footfall::proto footfall::grpc_std_proto CLI11::CLI11)

# footfall-demo: a headless engine loop through the client library (and nothing else of ours).
add_executable(footfall-demo tools/demo_main.cc)
footfall_warnings(footfall-demo)
target_link_libraries(footfall-demo PRIVATE footfall::client CLI11::CLI11 fmt::fmt)
set_target_properties(footfall-demo PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

# Engine integration examples (the Unreal AnimInstance steps), tested in tests/client.
add_subdirectory(examples)

# Install: the library, its headers and an exported package (find_package(footfall CONFIG)),
# all in component "client" so that `cmake --install build --component client` installs just
# what an engine needs.
install(TARGETS footfall_client EXPORT footfallTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT client NAMELINK_COMPONENT client
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT client
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT client)
install(DIRECTORY include/footfall DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT client)
set(_footfall_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/footfall)
install(EXPORT footfallTargets NAMESPACE footfall:: DESTINATION ${_footfall_cmake_dir}
  COMPONENT client)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/footfallConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/footfallConfig.cmake INSTALL_DESTINATION ${_footfall_cmake_dir})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/footfallConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/footfallConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/footfallConfigVersion.cmake
  DESTINATION ${_footfall_cmake_dir} COMPONENT client)
install(TARGETS footfall-demo RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT demo)

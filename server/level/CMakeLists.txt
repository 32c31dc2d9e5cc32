# footfall::level: Embree scenes, level file loaders, LevelStore, the demo level. No gRPC.
add_library(footfall_level STATIC
  embree_device.cc
  mesh_data.cc
  level.cc
  level_store.cc
  level_file.cc
  obj_loader.cc
  gltf_loader.cc
  demo_level.cc
  quote_input.cc
)
add_library(footfall::level ALIAS footfall_level)
footfall_warnings(footfall_level)
target_include_directories(footfall_level PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(footfall_level PUBLIC footfall::core embree PRIVATE spdlog::spdlog)
if(FOOTFALL_FUZZ)
  # The fuzz build compiles tinygltf itself, instrumented (tests/fuzz/tinygltf_impl.cc), so that
  # libFuzzer sees its coverage and ASan its reads; the packaged libtinygltf.so is neither.
  target_link_libraries(footfall_level PRIVATE footfall_fuzz_tinygltf)
else()
  target_link_libraries(footfall_level PRIVATE TinyGLTF::TinyGLTF)
endif()

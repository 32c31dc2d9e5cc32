# footfall::core: pure math. GLM only: no gRPC, no Embree, no I/O.
add_library(footfall_core STATIC
  contact.cc
  continuity.cc
  foot_lock.cc
  foot_rotation.cc
  footprint.cc
  settings.cc
  solver.cc
)
add_library(footfall::core ALIAS footfall_core)
footfall_warnings(footfall_core)
set_target_properties(footfall_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(footfall_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(footfall_core PUBLIC glm::glm)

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
# Position-independent (the C ABI's shared library links it), but no function of the core is ever
# interposed: without this GCC will not inline the solver's stages (solver_stages.h) into
# SolveCharacter, which costs the solver ~4% (docs/PERFORMANCE.md).
target_compile_options(footfall_core PRIVATE -fno-semantic-interposition)
target_include_directories(footfall_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(footfall_core PUBLIC glm::glm)

# footfall-replay (issue 6): replays a motion-capture clip over a level through the client
# library to a real footfall server and measures foot contact; plus its quality test.
#   footfall_replay_lib  the tool's pieces (BVH reader, placement, evaluation, plots, reports)
#   footfall-replay      the tool (build/bin/footfall-replay)
#   footfall_replay_tests  BVH reader and evaluation units, and the deterministic replay (label replay)
add_library(footfall_replay_lib STATIC
  bvh.cc
  clip.cc
  clip_contact.cc
  evaluation.cc
  path_probe.cc
  placement.cc
  plots.cc
  replay.cc
  report.cc
  scenarios.cc
  server_process.cc
  svg.cc
  sweep.cc
  terrain_gen.cc
)
footfall_warnings(footfall_replay_lib)
target_include_directories(footfall_replay_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(footfall_replay_lib PRIVATE
                           FOOTFALL_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
target_link_libraries(footfall_replay_lib PUBLIC footfall::client footfall::level
                      nlohmann_json::nlohmann_json fmt::fmt glm::glm)

add_executable(footfall-replay replay_main.cc)
footfall_warnings(footfall-replay)
target_compile_definitions(footfall-replay PRIVATE FOOTFALL_DATA_DIR="${FOOTFALL_DATA_DIR}")
target_link_libraries(footfall-replay PRIVATE footfall_replay_lib CLI11::CLI11)
add_dependencies(footfall-replay footfall-server)

footfall_add_test(footfall_replay_tests
  SOURCES bvh_test.cc replay_test.cc sweep_units_test.cc
  LIBS footfall_replay_lib
  LABELS replay)
add_dependencies(footfall_replay_tests footfall-server)

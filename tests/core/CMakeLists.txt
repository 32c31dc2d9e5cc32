# Core tests: analytic ground only (analytic_ground.h), no Embree, no gRPC.
footfall_add_test(footfall_core_tests
  SOURCES
    allocation_test.cc
    continuity_test.cc
    foot_algorithms_test.cc
    foot_lock_test.cc
    moving_ground_test.cc
    foot_rotation_test.cc
    footprint_test.cc
    ground_probe_test.cc
    ground_safety_test.cc
    pelvis_test.cc
    reach_test.cc
    plant_prediction_test.cc
    settings_test.cc
    smoothing_test.cc
    stages_test.cc
    weights_test.cc
  LIBS footfall::core
  LABELS core)

# footfall-solver-figure: the README's picture of ankle vs toes (docs/ankle_vs_toes.svg).
add_executable(footfall-solver-figure solver_figure_main.cc)
footfall_warnings(footfall-solver-figure)
target_include_directories(footfall-solver-figure PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(footfall-solver-figure PRIVATE footfall::core CLI11::CLI11)

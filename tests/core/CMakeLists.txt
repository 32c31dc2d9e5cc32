# Core tests: analytic ground only (analytic_ground.h), no Embree, no gRPC.
footfall_add_test(footfall_core_tests
  SOURCES
    allocation_test.cc
    foot_algorithms_test.cc
    foot_lock_test.cc
    footprint_test.cc
    ground_probe_test.cc
    ground_safety_test.cc
    pelvis_test.cc
    plant_prediction_test.cc
    settings_test.cc
    smoothing_test.cc
    weights_test.cc
  LIBS footfall::core
  LABELS core)

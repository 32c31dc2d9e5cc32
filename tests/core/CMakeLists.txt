footfall_add_test(footfall_core_tests
  SOURCES settings_test.cc
  LIBS footfall::core
  LABELS core)

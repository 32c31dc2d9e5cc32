footfall_add_test(footfall_loader_tests
  SOURCES obj_loader_test.cc gltf_loader_test.cc level_file_test.cc quote_input_test.cc
  LIBS footfall::level nlohmann_json::nlohmann_json
  LABELS level)
footfall_add_test(footfall_level_tests
  SOURCES level_raycast_test.cc level_store_test.cc demo_level_test.cc moving_parts_test.cc
  LIBS footfall::level
  LABELS level)

# Engine integration examples, compiled and tested (tests/client) so that they stay true.
# footfall_unreal_example: the steps of an Unreal AnimInstance (EngineFrame::kUnreal, cm, Z up)
# on the client library; no Unreal Engine here, so Unreal's types are stand-ins.
add_library(footfall_unreal_example STATIC unreal_anim_instance.cc)
footfall_warnings(footfall_unreal_example)
target_include_directories(footfall_unreal_example PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(footfall_unreal_example PUBLIC footfall::client)

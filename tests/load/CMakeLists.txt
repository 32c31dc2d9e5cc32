# footfall-load: the open-loop load generator (issue 5). ctest runs it for ~2 s against a server
# it spawns in-process (label bench): every frame answered, no errors; no timing assertions.
add_executable(footfall-load load_main.cc load_stream.cc level_client.cc)
footfall_warnings(footfall-load)
target_compile_definitions(footfall-load PRIVATE FOOTFALL_DATA_DIR="${FOOTFALL_DATA_DIR}")
target_include_directories(footfall-load PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(footfall-load PRIVATE footfall_bench_frames footfall_bench_echo
                      footfall::service CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)
add_test(NAME bench.footfall_load_smoke
         COMMAND footfall-load --spawn --streams 4 --characters 10 --rate-hz 20 --duration-s 1.5
                 --warmup-s 0.5 --reload-every 0.7 --strict --json ${CMAKE_CURRENT_BINARY_DIR}/load_smoke.json)
set_tests_properties(bench.footfall_load_smoke PROPERTIES LABELS bench TIMEOUT 120)
# The same streams against the raw echo baseline: every frame echoed and matched to its send.
add_test(NAME bench.footfall_load_echo_smoke
         COMMAND footfall-load --spawn --echo --streams 4 --characters 10 --rate-hz 20
                 --duration-s 1 --warmup-s 0.5 --strict)
set_tests_properties(bench.footfall_load_echo_smoke PROPERTIES LABELS bench TIMEOUT 120)
# Streams that never read beside one that does: the mode runs, every silent stream ends when
# cancelled, and the reading stream's answers are all well-formed (not --strict: beside the
# silent ones a frame may be skipped, latest wins).
add_test(NAME bench.footfall_load_silent_smoke
         COMMAND footfall-load --spawn --streams 1 --characters 10 --rate-hz 20 --duration-s 1
                 --warmup-s 0.2 --silent-streams 20 --silent-rate-hz 10 --silent-lead-s 0.5)
set_tests_properties(bench.footfall_load_silent_smoke PROPERTIES LABELS bench TIMEOUT 120)

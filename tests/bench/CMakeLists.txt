# Benchmarks. footfall-bench is the one-run report of issue 5 (docs/PERFORMANCE.md);
# footfall_solver_benchmark is the Google Benchmark of the solver beside raw Embree. ctest runs
# each briefly as a smoke test (label bench): they must run and answer every frame, not be fast.
find_package(benchmark REQUIRED)
find_package(Bullet REQUIRED)

# Standing characters and their PoseFrames (nested and packed); also used by tests/load.
add_library(footfall_bench_frames STATIC characters.cc pose_frames.cc)
footfall_warnings(footfall_bench_frames)
target_include_directories(footfall_bench_frames PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(footfall_bench_frames PUBLIC footfall::proto footfall::core)

# Raw Embree and generated terrain: what the benchmarks compare footfall with.
add_library(footfall_bench_support STATIC raw_embree.cc terrain.cc)
footfall_warnings(footfall_bench_support)
target_include_directories(footfall_bench_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(footfall_bench_support PUBLIC footfall_bench_frames footfall::level
                      footfall::core embree)

# The raw gRPC echo baseline (its service and its server); also used by tests/load.
footfall_proto_library(footfall_bench_echo_proto footfall/bench/echo)
add_library(footfall_bench_echo STATIC echo_server.cc)
footfall_warnings(footfall_bench_echo)
target_include_directories(footfall_bench_echo PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(footfall_bench_echo PUBLIC footfall_bench_echo_proto gRPC::grpc++)

add_executable(footfall_solver_benchmark solver_benchmark.cc)
footfall_warnings(footfall_solver_benchmark)
target_compile_definitions(footfall_solver_benchmark PRIVATE
                           FOOTFALL_DATA_DIR="${FOOTFALL_DATA_DIR}")
target_link_libraries(footfall_solver_benchmark PRIVATE footfall_bench_support footfall::core
                      benchmark::benchmark)
add_test(NAME bench.solver_smoke
         COMMAND footfall_solver_benchmark --benchmark_min_time=0.01)
set_tests_properties(bench.solver_smoke PROPERTIES LABELS bench TIMEOUT 300)

add_executable(footfall-bench bench_main.cc bullet_scene.cc machine_info.cc moving_bench.cc)
footfall_warnings(footfall-bench)
target_compile_definitions(footfall-bench PRIVATE FOOTFALL_DATA_DIR="${FOOTFALL_DATA_DIR}")
target_include_directories(footfall-bench SYSTEM PRIVATE ${BULLET_INCLUDE_DIRS})
target_link_libraries(footfall-bench PRIVATE footfall_bench_support footfall_bench_echo
                      footfall::service footfall::observe CLI11::CLI11 fmt::fmt
                      nlohmann_json::nlohmann_json ${BULLET_LIBRARIES})
add_test(NAME bench.footfall_bench_quick
         COMMAND footfall-bench --quick --json ${CMAKE_CURRENT_BINARY_DIR}/bench_quick.json)
set_tests_properties(bench.footfall_bench_quick PROPERTIES LABELS bench TIMEOUT 300)

# libFuzzer targets (FOOTFALL_FUZZ=ON, clang only; see README "Fuzzing"). Each is a libFuzzer
# binary footfall-fuzz-<name> and a ctest test `fuzz_<name>` (label `fuzz`) that runs it for
# FOOTFALL_FUZZ_SECONDS on its corpus:
#   <build>/tests/fuzz/corpus/<name>   the working corpus (written: what the runs found)
#   tests/fuzz/corpus/<name>           the committed seeds (read only: from the tests and
#                                      tests/fuzz/make_seeds.py; crashes found become files here)
#   <build>/tests/fuzz/data_seeds/<name>  seeds cut from FOOTFALL_DATA_DIR, when it exists
# Crashes, leaks and timeouts go to <build>/tests/fuzz/artifacts/<name>/ (crash-<sha1> etc.).
set(FOOTFALL_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz_* ctest test fuzzes")

set(_seed_root "${CMAKE_CURRENT_SOURCE_DIR}/corpus")
set(_work_root "${CMAKE_CURRENT_BINARY_DIR}/corpus")
set(_data_root "${CMAKE_CURRENT_BINARY_DIR}/data_seeds")
set(_artifact_root "${CMAKE_CURRENT_BINARY_DIR}/artifacts")

# Seeds from the real files, cut small (a fuzzer input of 100 KB runs 100x slower than 1 KB).
if(EXISTS "${FOOTFALL_DATA_DIR}/levels/nav_test.obj")
  file(STRINGS "${FOOTFALL_DATA_DIR}/levels/nav_test.obj" _obj_lines LIMIT_COUNT 300)
  list(JOIN _obj_lines "\n" _obj_head)
  file(WRITE "${_data_root}/obj/nav_test_head.obj" "${_obj_head}\n")
endif()

function(footfall_fuzz_target name)
  add_executable(footfall-fuzz-${name} ${ARGN})
  footfall_warnings(footfall-fuzz-${name})
  target_compile_options(footfall-fuzz-${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(footfall-fuzz-${name} PRIVATE -fsanitize=fuzzer)
  target_include_directories(footfall-fuzz-${name} PRIVATE ${PROJECT_SOURCE_DIR})
  file(MAKE_DIRECTORY "${_work_root}/${name}" "${_artifact_root}/${name}")
  set(_corpora "${_work_root}/${name}" "${_seed_root}/${name}")
  if(EXISTS "${_data_root}/${name}")
    list(APPEND _corpora "${_data_root}/${name}")
  endif()
  add_test(NAME fuzz_${name}
           COMMAND footfall-fuzz-${name} -max_total_time=${FOOTFALL_FUZZ_SECONDS} -timeout=10
                   -rss_limit_mb=2048 -print_final_stats=1
                   -artifact_prefix=${_artifact_root}/${name}/ ${_corpora})
  set_tests_properties(fuzz_${name} PROPERTIES LABELS fuzz
                       TIMEOUT 600)
endfunction()

footfall_fuzz_target(obj obj_fuzz.cc)
target_link_libraries(footfall-fuzz-obj PRIVATE footfall::level)
footfall_fuzz_target(gltf gltf_fuzz.cc)
target_link_libraries(footfall-fuzz-gltf PRIVATE footfall::level)
footfall_fuzz_target(upload upload_fuzz.cc)
target_link_libraries(footfall-fuzz-upload PRIVATE footfall::service)
footfall_fuzz_target(pose_frame pose_frame_fuzz.cc)
target_link_libraries(footfall-fuzz-pose_frame PRIVATE footfall::service)

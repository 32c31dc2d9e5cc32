find_package(GTest REQUIRED)
include(GoogleTest)

# Tests that read ../shared/data skip with a visible notice when it is absent.
if(EXISTS "${FOOTFALL_DATA_DIR}/levels/nav_test.obj")
  message(STATUS "footfall: real data found at ${FOOTFALL_DATA_DIR}")
else()
  message(WARNING "footfall: no real data at FOOTFALL_DATA_DIR=${FOOTFALL_DATA_DIR}; "
                  "tests that need it will be SKIPPED")
endif()

add_library(footfall_test_support INTERFACE)
target_include_directories(footfall_test_support INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_definitions(footfall_test_support INTERFACE
                           FOOTFALL_DATA_DIR="${FOOTFALL_DATA_DIR}"
                           FOOTFALL_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
target_link_libraries(footfall_test_support INTERFACE GTest::gtest GTest::gmock GTest::gtest_main)

# footfall_add_test(NAME sources... LIBS libs...): one gtest binary, each case a ctest test.
function(footfall_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  footfall_warnings(${name})
  target_link_libraries(${name} PRIVATE footfall_test_support ${ARG_LIBS})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
endfunction()

add_subdirectory(core)
add_subdirectory(level)
add_subdirectory(service)
add_subdirectory(bench)
add_subdirectory(load)
add_subdirectory(client)
add_subdirectory(e2e)
add_subdirectory(replay)
add_subdirectory(unity)

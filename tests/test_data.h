// Where tests find the real data (../shared/data, the CMake cache variable FOOTFALL_DATA_DIR).
// A test that needs it calls FOOTFALL_REQUIRE_DATA(path) first: when the folder is absent (a
// user's fresh clone) the test is skipped with a visible notice instead of failing.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace footfall::testing {

inline std::filesystem::path DataDir() { return FOOTFALL_DATA_DIR; }
inline std::filesystem::path DataPath(const std::string& relative) { return DataDir() / relative; }
inline std::filesystem::path BinDir() { return FOOTFALL_BIN_DIR; }

}  // namespace footfall::testing

#define FOOTFALL_REQUIRE_DATA(relative)                                                   \
  do {                                                                                    \
    if (!std::filesystem::exists(::footfall::testing::DataPath(relative))) {              \
      GTEST_SKIP() << "real data not found: " << ::footfall::testing::DataPath(relative)  \
                   << " (set -DFOOTFALL_DATA_DIR=.../shared/data)";                       \
    }                                                                                     \
  } while (0)

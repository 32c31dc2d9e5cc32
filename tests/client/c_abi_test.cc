// The C programs tests/client/c_abi_smoke.c and c_abi_settings.c (compiled as C99, linked
// against the shared library only) run against a real server.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "tests/client/server_process.h"

namespace footfall::testing {
namespace {

// Runs bin/`program` SERVER_ADDRESS against a fresh server: it must exit 0, printing `ok_line`.
void RunCProgram(const std::string& program, const std::string& ok_line) {
  ServerProcess server;
  ASSERT_FALSE(server.address().empty()) << server.log();
  ChildProcess child(BinDir() / program, {server.address()},
                     server.scratch().path() / (program + ".log"));
  ASSERT_TRUE(child.WaitFor(std::chrono::seconds(30))) << child.Output();
  EXPECT_EQ(child.Wait(), 0) << child.Output();
  EXPECT_THAT(child.Output(), ::testing::HasSubstr(ok_line));
}

TEST(CAbi, ACProgramConnectsUploadsCorrectsAndStreamsThroughTheCAbi) {
  RunCProgram("footfall_c_abi_smoke", "c_abi_smoke: ok");
}

TEST(CAbi, EverySolverSettingSetFromCReachesTheServerAsTheFieldItNames) {
  RunCProgram("footfall_c_abi_settings", "c_abi_settings: ok");
}

}  // namespace
}  // namespace footfall::testing

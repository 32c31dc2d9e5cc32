// The C programs tests/client/c_abi_smoke.c and c_abi_settings.c (compiled as C99, linked
// against the shared library only) run against a real server.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/client/server_process.h"

namespace footfall::testing {
namespace {

TEST(CAbi, ACProgramConnectsUploadsCorrectsAndStreamsThroughTheCAbi) {
  ServerProcess server;
  ASSERT_FALSE(server.address().empty()) << server.log();
  ChildProcess program(BinDir() / "footfall_c_abi_smoke", {server.address()},
                       server.scratch().path() / "c_abi_smoke.log");
  ASSERT_TRUE(program.WaitFor(std::chrono::seconds(30))) << program.Output();
  EXPECT_EQ(program.Wait(), 0) << program.Output();
  EXPECT_THAT(program.Output(), ::testing::HasSubstr("c_abi_smoke: ok"));
}

TEST(CAbi, EverySolverSettingSetFromCReachesTheServerAsTheFieldItNames) {
  ServerProcess server;
  ASSERT_FALSE(server.address().empty()) << server.log();
  ChildProcess program(BinDir() / "footfall_c_abi_settings", {server.address()},
                       server.scratch().path() / "c_abi_settings.log");
  ASSERT_TRUE(program.WaitFor(std::chrono::seconds(30))) << program.Output();
  EXPECT_EQ(program.Wait(), 0) << program.Output();
  EXPECT_THAT(program.Output(), ::testing::HasSubstr("c_abi_settings: ok"));
}

}  // namespace
}  // namespace footfall::testing

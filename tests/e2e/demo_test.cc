// footfall-demo, the headless engine loop, as a user runs it: beside a server it walks its crowd
// and reports once a second; with no server it keeps running and says so.
// gcc 12 warns -Wmaybe-uninitialized inside libstdc++'s <regex> (std::function moves in
// _NFA::_M_insert_subexpr_*) when this file is built with -fsanitize=address -O1
// (scripts/sanitize.sh): a false alarm in the library's code, located in its headers, so it is
// silenced for this file, the one that uses <regex>, before those headers come in.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <regex>

#include "tests/client/server_process.h"

namespace footfall::testing {
namespace {

using ::testing::HasSubstr;

int CountMatches(const std::string& text, const std::regex& pattern) {
  return static_cast<int>(std::distance(std::sregex_iterator(text.begin(), text.end(), pattern),
                                        std::sregex_iterator()));
}

TEST(Demo, WalksACrowdBesideTheServerAndReportsOnceASecond) {
  ServerProcess server;
  ASSERT_FALSE(server.address().empty()) << server.log();
  ChildProcess demo(
      BinDir() / "footfall-demo",
      {"--server", server.address(), "--characters", "8", "--seconds", "2.5", "--frame", "unreal"},
      server.scratch().path() / "demo.log");
  ASSERT_TRUE(demo.WaitFor(std::chrono::seconds(30))) << demo.Output();
  ASSERT_EQ(demo.Wait(), 0) << demo.Output();
  const std::string out = demo.Output();
  EXPECT_EQ(CountMatches(out, std::regex(R"(rtt p50 [0-9.]+ ms p99 [0-9.]+ ms)")), 2) << out;
  EXPECT_THAT(out, HasSubstr("connected"));
  // Planted feet on the demo level: some of them grounded and locked every second.
  EXPECT_EQ(
      CountMatches(out, std::regex(R"(feet grounded [1-9][0-9]*% locked [1-9][0-9]*% of 16)")), 2)
      << out;
  EXPECT_THAT(out, HasSubstr("done: "));
  EXPECT_THAT(out, ::testing::Not(HasSubstr(" 0 answered")));
}

TEST(Demo, KeepsRunningWithWeightZeroWhenNoServerIsThere) {
  ScratchDir dir;
  ChildProcess demo(BinDir() / "footfall-demo", {"--server", "127.0.0.1:1", "--seconds", "1.5"},
                    dir.path() / "demo.log");
  ASSERT_TRUE(demo.WaitFor(std::chrono::seconds(30))) << demo.Output();
  ASSERT_EQ(demo.Wait(), 0) << demo.Output();
  const std::string out = demo.Output();
  EXPECT_THAT(out, HasSubstr("server not reachable yet, running anyway"));
  EXPECT_THAT(out, HasSubstr("server away, reconnecting"));
  EXPECT_EQ(CountMatches(out, std::regex(R"(done: [1-9][0-9]* frames submitted, 0 answered)")), 1)
      << out;
}

}  // namespace
}  // namespace footfall::testing

// footfall-replay --serve drives the viewer: the replay's own server comes up with the viewer,
// its stream shows in the stream list and its frames reach an event stream, on the level the
// replay uploaded.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "tests/client/server_process.h"
#include "tests/observe/observe_test_util.h"

namespace footfall::testing {
namespace {

TEST(ReplayServeTest, TheReplaysStreamAndLevelReachTheViewer) {
  ScratchDir scratch;
  // 1.5 s of the generated walk, derived contact only: six configurations in real time.
  ChildProcess replay(BinDir() / "footfall-replay",
                      {"--serve", "127.0.0.1:0", "--synthetic", "--frames", "0:90", "--contact",
                       "derived", "--no-png", "--out", (scratch.path() / "out").string()},
                      scratch.path() / "replay.log");
  std::string viewer = WaitForLine([&] { return replay.Output(); }, "viewer: open http://");
  ASSERT_FALSE(viewer.empty()) << replay.Output();
  viewer = viewer.substr(0, viewer.find('/'));

  // A stream with answered frames appears in the list.
  nlohmann::json stream;
  for (int i = 0; i < 1000 && stream.is_null(); ++i) {
    const nlohmann::json streams =
        nlohmann::json::parse(HttpGet("http://" + viewer + "/api/streams").body, nullptr, false);
    if (streams.is_array()) {
      for (const auto& s : streams) {
        if (s["frames"].get<int>() > 0) stream = s;
      }
    }
    if (stream.is_null()) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_FALSE(stream.is_null()) << replay.Output();
  const std::string level = stream["level"].get<std::string>();
  EXPECT_FALSE(level.empty());
  EXPECT_EQ(HttpGet("http://" + viewer + "/api/level?id=" + level).status, 200);

  // One event of that stream: the replay's walkers with their two feet.
  const HttpResponse events = HttpGet(
      "http://" + viewer + "/api/events?stream=" + std::to_string(stream["id"].get<int>()), 1500);
  const size_t at = events.body.find("data: ");
  ASSERT_NE(at, std::string::npos) << events.body.substr(0, 200);
  const nlohmann::json frame = nlohmann::json::parse(
      events.body.substr(at + 6, events.body.find('\n', at) - at - 6), nullptr, false);
  ASSERT_TRUE(frame.is_object());
  EXPECT_EQ(frame["level"], level);
  ASSERT_GT(frame["characters"].size(), 0u);
  EXPECT_EQ(frame["feet"].size(), 2 * frame["characters"].size());

  // The replay ends on its own and stops its server.
  EXPECT_TRUE(replay.WaitFor(std::chrono::seconds(60))) << replay.Output();
  EXPECT_EQ(replay.Wait(), 0) << replay.Output();
}

}  // namespace
}  // namespace footfall::testing

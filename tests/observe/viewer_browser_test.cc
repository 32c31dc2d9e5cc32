// --viewer in a real browser: footfall-server with the viewer, this test's own stream and the
// demo crowd (footfall-demo) streaming, the page opened in Debian's headless chromium. The page
// must show the level's triangles and, for the watched stream, feet where the stream's answers
// put them. Saves a screenshot (FOOTFALL_VIEWER_SCREENSHOT=path to keep it, e.g. docs/viewer.png).
#include <gmock/gmock.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "footfall/v1/level.grpc.pb.h"
#include "tests/client/server_process.h"
#include "tests/observe/chromium.h"
#include "tests/observe/observe_test_util.h"

namespace footfall::testing {
namespace {

using ::testing::HasSubstr;

// A stream of `characters` standing characters at ~60 Hz in lockstep; keeps every answer's
// corrected ankle positions by frame id.
class RecordedStream {
 public:
  RecordedStream(const std::shared_ptr<grpc::Channel>& channel, int characters)
      : stub_(pb::FootPlacementService::NewStub(channel)) {
    context_.set_deadline(std::chrono::system_clock::now() + std::chrono::minutes(5));
    stream_ = stub_->StreamCorrections(&context_);
    thread_ = std::thread([this, characters] {
      for (uint64_t id = 1; !stop_.load(); ++id) {
        if (!stream_->Write(StandingFrame(characters, id, "demo"))) break;
        pb::CorrectionFrame answer;
        if (!stream_->Read(&answer)) break;
        std::vector<std::array<float, 3>> feet;
        for (const pb::CharacterCorrection& c : answer.characters()) {
          for (const pb::FootCorrection& f : c.feet()) {
            feet.push_back({f.ik_position().x(), f.ik_position().y(), f.ik_position().z()});
          }
        }
        {
          std::lock_guard lock(mutex_);
          answers_[answer.frame_id()] = std::move(feet);
        }
        answered_.fetch_add(1);
        std::this_thread::sleep_for(std::chrono::milliseconds(16));
      }
      stream_->WritesDone();
      stream_->Finish();
    });
  }
  ~RecordedStream() {
    stop_.store(true);
    thread_.join();
  }
  uint64_t answered() const { return answered_.load(); }
  // The answer to `frame_id` (empty when unknown).
  std::vector<std::array<float, 3>> Answer(uint64_t frame_id) {
    std::lock_guard lock(mutex_);
    auto found = answers_.find(frame_id);
    return found == answers_.end() ? std::vector<std::array<float, 3>>{} : found->second;
  }

 private:
  std::unique_ptr<pb::FootPlacementService::Stub> stub_;
  grpc::ClientContext context_;
  std::unique_ptr<grpc::ClientReaderWriter<pb::PoseFrame, pb::CorrectionFrame>> stream_;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> answered_{0};
  std::mutex mutex_;
  std::map<uint64_t, std::vector<std::array<float, 3>>> answers_;
  std::thread thread_;
};

// Polls `expression` in the page until it is true (up to `seconds`).
bool WaitInPage(Chromium* browser, const std::string& expression, int seconds) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
  while (std::chrono::steady_clock::now() < deadline) {
    const nlohmann::json value = browser->Evaluate(expression);
    if (value.is_boolean() && value.get<bool>()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  return false;
}

TEST(ViewerBrowserTest, ChromiumShowsTheLevelAndTheStreamsFeetWhereTheAnswersPutThem) {
  ASSERT_TRUE(std::filesystem::exists(kChromium)) << "install Debian's chromium";
  ServerProcess server({"--viewer", "127.0.0.1:0"});
  ASSERT_FALSE(server.address().empty()) << server.log();
  std::string viewer = WaitForLine([&] { return server.log(); }, "viewer on http://");
  ASSERT_FALSE(viewer.empty()) << server.log();
  viewer = viewer.substr(0, viewer.find('/'));

  auto channel = grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials());
  RecordedStream ours(channel, 6);  // stream 1
  // Stream 1 is ours: the demo crowd starts once it is open (and becomes stream 2).
  for (int i = 0; i < 500 && ours.answered() == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_GT(ours.answered(), 0u);
  ChildProcess crowd(BinDir() / "footfall-demo",
                     {"--server", server.address(), "--characters", "24", "--seconds", "120"},
                     server.scratch().path() / "demo.log");

  // The level's triangle count, as the server reports it.
  auto levels = pb::LevelService::NewStub(channel);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  pb::ListLevelsResponse list;
  ASSERT_TRUE(levels->ListLevels(&context, pb::ListLevelsRequest(), &list).ok());
  ASSERT_EQ(list.levels_size(), 1);
  const uint64_t triangles = list.levels(0).triangle_count();

  ScratchDir scratch;
  Chromium browser(scratch.path());
  ASSERT_TRUE(browser.ok()) << "chromium did not come up";
  ASSERT_FALSE(browser.Navigate("http://" + viewer + "/?stream=1").contains("error"));
  ASSERT_TRUE(WaitInPage(&browser,
                         "window.footfallViewer !== undefined && window.footfallViewer.ready && "
                         "window.footfallViewer.framesShown > 0",
                         90))
      << browser.Evaluate("JSON.stringify(window.footfallViewer)").dump();

  // The scene holds the level's triangles (the demo level has no degenerate ones).
  EXPECT_EQ(browser.Evaluate("window.footfallViewer.levelTriangles"), triangles);
  EXPECT_EQ(browser.Evaluate("window.footfallViewer.levelId"), "demo");
  EXPECT_EQ(browser.Evaluate("window.footfallViewer.errors.length"), 0)
      << browser.Evaluate("JSON.stringify(window.footfallViewer.errors)").dump();

  // The feet shown (read from the scene's markers) are the answers to the frame shown. Read
  // both in one evaluation so they belong to the same frame.
  const nlohmann::json shown = browser.Evaluate(
      "({frame: window.footfallViewer.frameId, stream: window.footfallViewer.stream, "
      "feet: window.footfallViewer.feet})");
  ASSERT_TRUE(shown.is_object());
  EXPECT_EQ(shown["stream"], 1);
  const auto answer = ours.Answer(shown["frame"].get<uint64_t>());
  ASSERT_EQ(answer.size(), 12u) << shown.dump();
  ASSERT_EQ(shown["feet"].size(), answer.size());
  for (size_t i = 0; i < answer.size(); ++i) {
    for (size_t axis = 0; axis < 3; ++axis) {
      EXPECT_NEAR(shown["feet"][i][axis].get<double>(), answer[i][axis], 1e-3)
          << "foot " << i << " axis " << axis;
    }
  }
  // Some of the feet are on the ground at 0.08 m (the ankle height over the flat lane).
  EXPECT_NEAR(answer[0][1], 0.08, 0.02);

  // The stream list names both streams, ours and the demo crowd.
  const nlohmann::json streams =
      nlohmann::json::parse(HttpGet("http://" + viewer + "/api/streams").body, nullptr, false);
  ASSERT_TRUE(streams.is_array());
  EXPECT_GE(streams.size(), 2u) << streams.dump() << crowd.Output();

  // The demo crowd, followed by the camera: the picture in the README.
  browser.Evaluate("watch(2); setFollow('3'); true");
  EXPECT_TRUE(WaitInPage(&browser,
                         "window.footfallViewer.stream === 2 && "
                         "window.footfallViewer.feet.length === 48",
                         60));
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const std::filesystem::path png = scratch.path() / "viewer.png";
  const size_t bytes = browser.Screenshot(png);
  EXPECT_GT(bytes, 20000u) << "a blank page compresses to a few KB";
  if (const char* keep = std::getenv("FOOTFALL_VIEWER_SCREENSHOT"); keep != nullptr && bytes) {
    std::filesystem::copy_file(png, keep, std::filesystem::copy_options::overwrite_existing);
  }
  std::ifstream file(png, std::ios::binary);
  char magic[8] = {};
  file.read(magic, 8);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
}

}  // namespace
}  // namespace footfall::testing

// 20 real browsers at once, one that disconnects and one that never reads leave the engine's
// stream untouched: Debian's headless chromium (4 processes of 5 tabs each, over the DevTools
// protocol, tests/observe/chromium.h) shows a stream's frames while that stream keeps being
// answered, every frame, none skipped, the answers bit for bit those of the same frames unwatched,
// and its round trips within a loose bound of the same stream's with no viewer (measured first, in
// this test, with the same 20 pages open and rendering but watching nothing: what is compared is
// what watching adds, not what 20 software-WebGL pages cost a shared machine). The server and its
// viewer run in process, on port 0. About 85 s at load 25 on 2 cores (most of it the pages
// loading), so under 60 s only on a quieter machine.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "server/observe/viewer_server.h"
#include "server/service/server.h"
#include "tests/client/server_process.h"
#include "tests/observe/chromium.h"
#include "tests/observe/observe_test_util.h"

namespace footfall::testing {
namespace {

using Clock = std::chrono::steady_clock;

constexpr int kTabs = 20;
// Chromium opens at most 6 connections to one host:port per profile, and each EventSource holds
// one: 4 browsers (processes with their own profiles) of 5 tabs each, one more tab in the first.
constexpr int kBrowsers = 4;
constexpr int kFrames = 150;     // per measured run, ~60 Hz
constexpr int kCharacters = 50;  // per frame

// One lockstep run of a stream: its answers (timing field cleared) and round trips (ms).
struct StreamRun {
  std::vector<std::string> answers;
  std::vector<double> rtt_ms;
  uint64_t skipped = 0;
  int errors = 0;
};

// p-th quantile (nearest rank) of `values`.
double Quantile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const size_t rank = static_cast<size_t>(p * static_cast<double>(values.size() - 1));
  return values[rank];
}

// A raw HTTP client of /api/events with a 4 KB receive buffer that never reads a byte.
int NeverReadingBrowser(int port, uint64_t stream_id) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  int small = 4096;
  setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &small, sizeof(small));
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) != 0) return -1;
  const std::string request = "GET /api/events?stream=" + std::to_string(stream_id) +
                              " HTTP/1.1\r\nHost: x\r\nAccept: text/event-stream\r\n\r\n";
  if (send(fd, request.data(), request.size(), 0) < 0) return -1;
  return fd;
}

class ViewerCrowdTest : public ::testing::Test {
 protected:
  void SetUp() override {
    service::ServerOptions options;
    options.listen = "127.0.0.1:0";
    options.threads = 2;
    options.frame_feed = true;
    auto server = service::Server::Start(options);
    ASSERT_TRUE(server.ok()) << server.status().message();
    server_ = std::move(*server);
    observe::ViewerOptions viewer_options;
    viewer_options.address = "127.0.0.1:0";
    auto viewer = observe::ViewerServer::Start(viewer_options, server_.get());
    ASSERT_TRUE(viewer.ok()) << viewer.status().message();
    viewer_ = std::move(*viewer);
    stub_ = pb::FootPlacementService::NewStub(
        grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials()));
  }
  void TearDown() override {
    viewer_.reset();
    if (server_) server_->Shutdown();
  }

  std::string Url(const std::string& path) const { return "http://" + viewer_->address() + path; }

  int Watchers(uint64_t stream_id) {
    const nlohmann::json streams =
        nlohmann::json::parse(HttpGet(Url("/api/streams")).body, nullptr, false);
    if (!streams.is_array()) return -1;
    for (const auto& s : streams) {
      if (s["id"] == stream_id) return s["watchers"].get<int>();
    }
    return -1;
  }
  int WaitForWatchers(uint64_t stream_id, int count, int seconds = 60) {
    const auto deadline = Clock::now() + std::chrono::seconds(seconds);
    while (Watchers(stream_id) != count && Clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return Watchers(stream_id);
  }

  // Sends frames 1..kFrames in lockstep at ~60 Hz on an open stream; `first` runs after the
  // first answer (not measured), the rest are measured.
  template <typename First>
  StreamRun Run(First first) {
    StreamRun run;
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(120));
    auto stream = stub_->StreamCorrections(&context);
    for (int i = 0; i <= kFrames; ++i) {
      const pb::PoseFrame frame = StandingFrame(kCharacters, static_cast<uint64_t>(i + 1), "demo");
      const Clock::time_point start = Clock::now();
      pb::CorrectionFrame answer;
      if (!stream->Write(frame) || !stream->Read(&answer)) {
        ++run.errors;
        break;
      }
      const double rtt_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
      run.skipped += answer.skipped_frames();
      run.errors += !answer.error().empty();
      answer.clear_server_time_us();
      run.answers.push_back(answer.SerializeAsString());
      if (i == 0) {
        first();
      } else {
        run.rtt_ms.push_back(rtt_ms);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(16));
    }
    stream->WritesDone();
    run.errors += !stream->Finish().ok();
    return run;
  }

  std::unique_ptr<service::Server> server_;
  std::unique_ptr<observe::ViewerServer> viewer_;
  std::unique_ptr<pb::FootPlacementService::Stub> stub_;
};

TEST_F(ViewerCrowdTest, TwentyChromiumPagesADisconnectAndAStalledReaderLeaveTheStreamUntouched) {
  ASSERT_TRUE(std::filesystem::exists(kChromium)) << "install Debian's chromium";
  ScratchDir scratch;
  // The browsers are up (and idle on about:blank) for both runs, so that both share their cost.
  std::vector<std::unique_ptr<Chromium>> browsers;
  for (int b = 0; b < kBrowsers; ++b) {
    const std::filesystem::path profile = scratch.path() / ("browser" + std::to_string(b));
    std::filesystem::create_directories(profile);
    browsers.push_back(std::make_unique<Chromium>(profile, 320, 240));
    ASSERT_TRUE(browsers.back()->ok()) << "chromium " << b << " did not come up";
  }

  // The 20 pages are open and rendering (WebGL in software) for both measured runs, watching
  // nothing yet, so that both runs share the browsers' load and the comparison shows what watching
  // adds.
  std::vector<Chromium::Page> tabs;
  for (int i = 0; i < kTabs; ++i) {
    tabs.push_back(browsers[static_cast<size_t>(i % kBrowsers)]->NewPage(Url("/?stream=999")));
    ASSERT_FALSE(tabs.back().session.empty()) << "tab " << i << ": " << tabs.back().error;
  }
  const auto in_tab = [&](int i, const std::string& expression) {
    return browsers[static_cast<size_t>(i % kBrowsers)]->EvaluateIn(tabs[static_cast<size_t>(i)],
                                                                    expression);
  };
  for (int i = 0; i < kTabs; ++i) {
    nlohmann::json loaded;
    for (int k = 0; k < 300 && loaded != true; ++k) {
      loaded = in_tab(i, "typeof watch === 'function' && window.footfallViewer !== undefined");
      if (loaded != true) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    ASSERT_EQ(loaded, true) << "tab " << i << " did not load the page";
  }
  // A stream to warm up (the characters' first frames): not compared.
  ASSERT_EQ(Run([] {}).errors, 0);
  // Stream 2: nobody watches (the pages are open, watching nothing).
  const StreamRun alone = Run([] {});
  ASSERT_EQ(alone.errors, 0);

  // Stream 3: the same frames, watched by the 20 pages, one more page that closes, and a reader
  // that never reads, all attached before the measured frames.
  int stalled_fd = -1;
  std::vector<int> shown(kTabs, -1);
  const StreamRun watched = Run([&] {
    const std::string page = Url("/?stream=3");
    for (int i = 0; i < kTabs; ++i) EXPECT_EQ(in_tab(i, "watch(3); true"), true) << "tab " << i;
    const Chromium::Page leaving = browsers[0]->NewPage(page);
    EXPECT_FALSE(leaving.session.empty()) << leaving.error;
    EXPECT_EQ(WaitForWatchers(3, kTabs + 1), kTabs + 1);
    EXPECT_TRUE(browsers[0]->ClosePage(leaving));  // the browser drops its connection
    EXPECT_EQ(WaitForWatchers(3, kTabs), kTabs);
    stalled_fd = NeverReadingBrowser(viewer_->port(), 3);
    EXPECT_GE(stalled_fd, 0);
    EXPECT_EQ(WaitForWatchers(3, kTabs + 1), kTabs + 1);
  });
  // Every tab showed frames of stream 3 (before it ended).
  for (int i = 0; i < kTabs; ++i) {
    const nlohmann::json frames = in_tab(i,
                                         "window.footfallViewer && window.footfallViewer.stream "
                                         "=== 3 ? window.footfallViewer.framesShown : -1");
    shown[static_cast<size_t>(i)] = frames.is_number() ? frames.get<int>() : -1;
  }
  ASSERT_EQ(watched.errors, 0);

  // Untouched: every frame answered, none skipped, the same answers as unwatched.
  EXPECT_EQ(alone.skipped, 0u);
  EXPECT_EQ(watched.skipped, 0u);
  ASSERT_EQ(watched.answers.size(), alone.answers.size());
  for (size_t i = 0; i < watched.answers.size(); ++i) {
    EXPECT_EQ(watched.answers[i], alone.answers[i]) << "answer " << i << " differs";
  }
  for (int i = 0; i < kTabs; ++i) EXPECT_GT(shown[static_cast<size_t>(i)], 0) << "tab " << i;

  // Round trips: a loose bound, the machine is shared and 20 tabs render WebGL in software on
  // its cores. The watched stream's median within 2x + 2 ms of the unwatched one's, its p95
  // within 3x + 10 ms.
  const double alone_p50 = Quantile(alone.rtt_ms, 0.5);
  const double alone_p95 = Quantile(alone.rtt_ms, 0.95);
  const double watched_p50 = Quantile(watched.rtt_ms, 0.5);
  const double watched_p95 = Quantile(watched.rtt_ms, 0.95);
  std::printf("round trip ms: unwatched p50 %.3f p95 %.3f; 20 tabs p50 %.3f p95 %.3f\n", alone_p50,
              alone_p95, watched_p50, watched_p95);
  EXPECT_LE(watched_p50, 2.0 * alone_p50 + 2.0);
  EXPECT_LE(watched_p95, 3.0 * alone_p95 + 10.0);

  // The stalled reader is closed by the write timeout, the tabs by the stream's end: nothing
  // stays open.
  tabs.clear();
  bool all_closed = false;
  for (int i = 0; i < 1500 && !all_closed; ++i) {
    all_closed = viewer_->event_streams() == 0;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(all_closed) << viewer_->event_streams() << " event streams still open";
  if (stalled_fd >= 0) close(stalled_fd);
}

}  // namespace
}  // namespace footfall::testing

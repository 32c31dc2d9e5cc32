// Viewers never touch the engine's stream: a viewer that disconnects, a browser that never
// reads, and 20 browsers at once (HTTP clients of the page's event stream, as EventSource is)
// watching a stream leave its answers bit for bit what the same frames get unwatched, every frame
// answered, none skipped. A server with its viewer, in process, on port 0.
#include <gmock/gmock.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "server/observe/viewer_server.h"
#include "server/service/server.h"
#include "tests/observe/observe_test_util.h"

namespace footfall::testing {
namespace {

constexpr int kFrames = 90;
constexpr int kCharacters = 50;

class ViewerIsolationTest : public ::testing::Test {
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
    channel_ = grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials());
    stub_ = pb::FootPlacementService::NewStub(channel_);
  }
  void TearDown() override {
    viewer_.reset();
    if (server_) server_->Shutdown();
  }

  std::string Url(const std::string& path) const { return "http://" + viewer_->address() + path; }

  // Watchers of `stream_id` as /api/streams reports them.
  int Watchers(uint64_t stream_id) {
    const nlohmann::json streams =
        nlohmann::json::parse(HttpGet(Url("/api/streams")).body, nullptr, false);
    if (!streams.is_array()) return -1;
    for (const auto& s : streams) {
      if (s["id"] == stream_id) return s["watchers"].get<int>();
    }
    return -1;
  }

  // Sends `frames` frames of `characters` in lockstep; `between` runs after the first answer.
  // The answers with their timing field cleared, serialized.
  template <typename Between>
  std::vector<std::string> RunStream(Between between, int frames = kFrames,
                                     int characters = kCharacters) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
    auto stream = stub_->StreamCorrections(&context);
    std::vector<std::string> answers;
    for (int i = 1; i <= frames; ++i) {
      EXPECT_TRUE(stream->Write(StandingFrame(characters, static_cast<uint64_t>(i), "demo")));
      pb::CorrectionFrame answer;
      EXPECT_TRUE(stream->Read(&answer));
      EXPECT_EQ(answer.skipped_frames(), 0u);
      EXPECT_TRUE(answer.error().empty()) << answer.error();
      answer.clear_server_time_us();
      answers.push_back(answer.SerializeAsString());
      if (i == 1) between();
      std::this_thread::sleep_for(std::chrono::milliseconds(10));  // ~60 Hz with the solve
    }
    stream->WritesDone();
    EXPECT_TRUE(stream->Finish().ok());
    return answers;
  }

  std::unique_ptr<service::Server> server_;
  std::unique_ptr<observe::ViewerServer> viewer_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<pb::FootPlacementService::Stub> stub_;
};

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

// An event-stream reader (what EventSource does) counting `data:` events until `stop`.
void ReadingBrowser(const std::string& url, std::atomic<bool>* stop, std::atomic<int>* events) {
  struct State {
    std::atomic<bool>* stop;
    std::atomic<int>* events;
  } state{stop, events};
  CURL* curl = curl_easy_init();
  curl_easy_setopt(curl, CURLOPT_URL, url.c_str());
  curl_easy_setopt(curl, CURLOPT_NOSIGNAL, 1L);
  curl_easy_setopt(curl, CURLOPT_TIMEOUT_MS, 60000L);
  curl_easy_setopt(
      curl, CURLOPT_WRITEFUNCTION, +[](char* data, size_t size, size_t n, void* out) -> size_t {
        auto* s = static_cast<State*>(out);
        const std::string_view chunk(data, size * n);
        for (size_t at = chunk.find("data: "); at != std::string_view::npos;
             at = chunk.find("data: ", at + 1)) {
          s->events->fetch_add(1);
        }
        return s->stop->load() ? 0 : size * n;  // 0 ends the transfer: the browser closes
      });
  curl_easy_setopt(curl, CURLOPT_WRITEDATA, &state);
  curl_easy_perform(curl);
  curl_easy_cleanup(curl);
}

TEST_F(ViewerIsolationTest, ViewersThatLeaveOrCrowdInLeaveTheStreamsAnswersUntouched) {
  // Stream 1: nobody watches.
  const std::vector<std::string> unwatched = RunStream([] {});

  // Stream 2: the same frames while viewers come, stall and go.
  int stalled_fd = -1;
  std::atomic<bool> stop{false};
  std::vector<std::atomic<int>> events(20);
  std::vector<std::thread> browsers;
  const std::vector<std::string> watched = RunStream([&] {
    const auto wait_for_watchers = [&](int count) {
      for (int i = 0; i < 500 && Watchers(2) != count; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      return Watchers(2);
    };
    // A viewer that disconnects as soon as the event stream answers: the viewer notices (at its
    // next write or keep-alive, within a second) and stops watching.
    std::atomic<bool> leave{true};
    std::atomic<int> first{0};
    ReadingBrowser(Url("/api/events?stream=2"), &leave, &first);
    EXPECT_EQ(wait_for_watchers(0), 0);
    // A browser that never reads.
    stalled_fd = NeverReadingBrowser(viewer_->port(), 2);
    ASSERT_GE(stalled_fd, 0);
    EXPECT_EQ(wait_for_watchers(1), 1);
    // 20 browsers at once, all watching before the frames go on.
    for (int i = 0; i < 20; ++i) {
      browsers.emplace_back(ReadingBrowser, Url("/api/events?stream=2"), &stop, &events[i]);
    }
    EXPECT_EQ(wait_for_watchers(21), 21);
  });
  stop.store(true);
  for (std::thread& b : browsers) b.join();

  ASSERT_EQ(watched.size(), unwatched.size());
  for (size_t i = 0; i < watched.size(); ++i) {
    EXPECT_EQ(watched[i], unwatched[i]) << "answer " << i << " differs";
  }
  for (int i = 0; i < 20; ++i) EXPECT_GT(events[i].load(), 0) << "browser " << i << " saw nothing";

  // The stalled browser is dropped by the write timeout, the others by closing: no event
  // stream stays open (nor a civetweb thread held).
  bool all_closed = false;
  for (int i = 0; i < 1500 && !all_closed; ++i) {
    all_closed = viewer_->event_streams() == 0;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(all_closed) << viewer_->event_streams() << " event streams still open";
  if (stalled_fd >= 0) close(stalled_fd);
}

// Drains `fd` until EOF or 10 s of silence; the `data:` events read, -1 when the connection was
// still open at the end.
int DrainEvents(int fd) {
  timeval timeout{10, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
  char buffer[65536];
  ssize_t n = 0;
  std::string drained;
  while ((n = recv(fd, buffer, sizeof(buffer), 0)) > 0)
    drained.append(buffer, static_cast<size_t>(n));
  close(fd);
  if (n != 0) return -1;
  int events = 0;
  for (size_t at = drained.find("data: "); at != std::string::npos;
       at = drained.find("data: ", at + 1)) {
    ++events;
  }
  return events;
}

TEST_F(ViewerIsolationTest, ABrowserThatNeverReadsLosesFramesNeverTheEngine) {
  // Large frames (1,000 characters, a few hundred KB of JSON each) fill the stalled socket's
  // buffers within a few frames; its writer then blocks and it misses frames, until the write
  // timeout closes it.
  constexpr int kLargeFrames = 60;
  constexpr int kLargeCharacters = 1000;
  const std::vector<std::string> unwatched = RunStream([] {}, kLargeFrames, kLargeCharacters);
  int stalled_fd = -1;
  std::atomic<bool> stop{false};
  std::atomic<int> read_events{0};
  std::thread reader;
  const std::vector<std::string> watched = RunStream(
      [&] {
        stalled_fd = NeverReadingBrowser(viewer_->port(), 2);
        reader = std::thread(ReadingBrowser, Url("/api/events?stream=2"), &stop, &read_events);
        for (int i = 0; i < 500 && Watchers(2) != 2; ++i) {
          std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
        EXPECT_EQ(Watchers(2), 2);
      },
      kLargeFrames, kLargeCharacters);
  stop.store(true);
  reader.join();
  ASSERT_EQ(watched.size(), unwatched.size());
  for (size_t i = 0; i < watched.size(); ++i) {
    EXPECT_EQ(watched[i], unwatched[i]) << "answer " << i << " differs";
  }
  ASSERT_GE(stalled_fd, 0);
  const int stalled_events = DrainEvents(stalled_fd);
  EXPECT_GE(stalled_events, 0) << "the server never closed the stalled browser";
  EXPECT_LT(stalled_events, read_events.load()) << "the never-reading browser never stalled";
  EXPECT_GT(read_events.load(), 0);
  bool all_closed = false;
  for (int i = 0; i < 1500 && !all_closed; ++i) {
    all_closed = viewer_->event_streams() == 0;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(all_closed) << viewer_->event_streams() << " event streams still open";
}

TEST_F(ViewerIsolationTest, TheApiAnswersBadRequestsWithTheirReason) {
  EXPECT_EQ(HttpGet(Url("/api/events?stream=abc")).status, 400);
  const HttpResponse missing = HttpGet(Url("/api/events?stream=99"));
  EXPECT_EQ(missing.status, 404);
  EXPECT_THAT(missing.body, ::testing::HasSubstr("stream 99 is not open"));
  const HttpResponse level = HttpGet(Url("/api/level?id=nope"));
  EXPECT_EQ(level.status, 404);
  EXPECT_THAT(level.body, ::testing::HasSubstr("level \"nope\" is not loaded"));
  // The demo level's blob: magic, counts, and exactly the bytes they announce.
  const HttpResponse demo = HttpGet(Url("/api/level?id=demo"));
  ASSERT_EQ(demo.status, 200);
  ASSERT_GE(demo.body.size(), 12u);
  EXPECT_EQ(demo.body.substr(0, 4), "FFLV");
  uint32_t vertices = 0;
  uint32_t triangles = 0;
  std::memcpy(&vertices, demo.body.data() + 4, 4);
  std::memcpy(&triangles, demo.body.data() + 8, 4);
  EXPECT_EQ(triangles, server_->levels().Get("demo")->info().triangle_count);
  EXPECT_EQ(demo.body.size(), 12u + vertices * 12u + triangles * 13u);
  const HttpResponse page = HttpGet(Url("/"));
  EXPECT_EQ(page.status, 200);
  EXPECT_THAT(page.body, ::testing::HasSubstr("<script src=\"viewer.js\"></script>"));
  EXPECT_EQ(HttpGet(Url("/three.min.js")).status, 200);
  EXPECT_EQ(HttpGet(Url("/nothing-here")).status, 404);
}

}  // namespace
}  // namespace footfall::testing

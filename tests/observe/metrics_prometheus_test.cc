// --metrics as an operator uses it: the real footfall-server scraped by Debian's real
// `prometheus`, queried over Prometheus's HTTP API, and its text checked by `promtool`.
#include <gmock/gmock.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "tests/client/server_process.h"
#include "tests/observe/observe_test_util.h"

namespace footfall::testing {
namespace {

using ::testing::HasSubstr;

constexpr const char* kPrometheus = "/usr/bin/prometheus";
constexpr const char* kPromtool = "/usr/bin/promtool";

void SetDeadline(grpc::ClientContext* context, int ms = 10000) {
  context->set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(ms));
}

// What the test sent, to compare with what Prometheus reports.
struct Sent {
  int correct_ok = 0;
  int correct_not_found = 0;
  int stream_frames = 0;
  int feet = 0;
};

class MetricsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = std::make_unique<ServerProcess>(std::vector<std::string>{"--metrics", "127.0.0.1:0"});
    ASSERT_FALSE(server_->address().empty()) << server_->log();
    metrics_address_ = WaitForLine([&] { return server_->log(); }, "metrics on http://");
    ASSERT_THAT(metrics_address_, HasSubstr("/metrics")) << server_->log();
    metrics_address_ = metrics_address_.substr(0, metrics_address_.find('/'));
    channel_ = grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials());
    placement_ = pb::FootPlacementService::NewStub(channel_);
  }

  // `n` Correct calls of `characters` standing characters, on `level`.
  void Correct(int n, int characters, const std::string& level, Sent* sent) {
    for (int i = 0; i < n; ++i) {
      grpc::ClientContext context;
      SetDeadline(&context);
      pb::CorrectionFrame answer;
      const grpc::Status status = placement_->Correct(
          &context, StandingFrame(characters, static_cast<uint64_t>(i), level), &answer);
      if (status.ok()) {
        ++sent->correct_ok;
        sent->feet += 2 * characters;
      } else {
        ASSERT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND) << status.error_message();
        ++sent->correct_not_found;
      }
    }
  }

  // One stream of `frames` frames, each answered before the next is sent.
  void Stream(int frames, int characters, Sent* sent) {
    grpc::ClientContext context;
    SetDeadline(&context, 30000);
    auto stream = placement_->StreamCorrections(&context);
    for (int i = 0; i < frames; ++i) {
      ASSERT_TRUE(stream->Write(StandingFrame(characters, static_cast<uint64_t>(i), "demo")));
      pb::CorrectionFrame answer;
      ASSERT_TRUE(stream->Read(&answer));
      ASSERT_EQ(answer.characters_size(), characters);
      ++sent->stream_frames;
      sent->feet += 2 * characters;
    }
    stream->WritesDone();
    ASSERT_TRUE(stream->Finish().ok());
  }

  std::unique_ptr<ServerProcess> server_;
  std::string metrics_address_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<pb::FootPlacementService::Stub> placement_;
};

// Runs `command` with `input` on its stdin; its exit code, its output in `output`.
int RunWithInput(const std::string& command, const std::string& input, std::string* output,
                 const std::filesystem::path& scratch) {
  const std::filesystem::path in = scratch / "stdin.txt";
  const std::filesystem::path out = scratch / "stdout.txt";
  std::ofstream(in, std::ios::binary) << input;
  const int status =
      std::system((command + " < " + in.string() + " > " + out.string() + " 2>&1").c_str());
  std::ifstream read(out);
  output->assign(std::istreambuf_iterator<char>(read), std::istreambuf_iterator<char>());
  return WEXITSTATUS(status);
}

TEST_F(MetricsTest, TextHasTheGrpcAndFootfallMetricsAndPassesPromtool) {
  Sent sent;
  Correct(3, 4, "demo", &sent);
  Correct(2, 1, "no-such-level", &sent);
  Stream(5, 3, &sent);
  const HttpResponse scrape = HttpGet("http://" + metrics_address_ + "/metrics");
  ASSERT_EQ(scrape.status, 200);
  const std::string& text = scrape.body;
  EXPECT_THAT(text, HasSubstr("grpc_server_started_total{grpc_method=\"Correct\","
                              "grpc_service=\"footfall.v1.FootPlacementService\","
                              "grpc_type=\"unary\"} 5"));
  EXPECT_THAT(text, HasSubstr("grpc_server_handled_total{grpc_code=\"OK\",grpc_method=\"Correct\","
                              "grpc_service=\"footfall.v1.FootPlacementService\","
                              "grpc_type=\"unary\"} 3"));
  EXPECT_THAT(text, HasSubstr("grpc_server_handled_total{grpc_code=\"NOT_FOUND\","
                              "grpc_method=\"Correct\""));
  EXPECT_THAT(text,
              HasSubstr("grpc_server_handling_seconds_bucket{grpc_method=\"StreamCorrections\""));
  EXPECT_THAT(text, HasSubstr("footfall_frames_solved_total{rpc=\"stream\"} 5"));
  EXPECT_THAT(text, HasSubstr("footfall_frames_solved_total{rpc=\"correct\"} 3"));
  EXPECT_THAT(text, HasSubstr("footfall_feet_solved_total{rpc=\"correct\"} 24"));
  EXPECT_THAT(text, HasSubstr("footfall_feet_solved_total{rpc=\"stream\"} 30"));
  EXPECT_THAT(text, HasSubstr("footfall_characters_solved_total{rpc=\"stream\"} 15"));
  EXPECT_THAT(text, HasSubstr("footfall_frame_server_seconds_count 8"));
  EXPECT_THAT(text, HasSubstr("footfall_level_triangles{level=\"demo\"}"));
  EXPECT_THAT(text, HasSubstr("footfall_levels_loaded 1"));
  EXPECT_THAT(text, HasSubstr("footfall_open_streams 0"));
  EXPECT_THAT(text, HasSubstr("process_resident_memory_bytes"));
  EXPECT_THAT(text, ::testing::ContainsRegex("footfall_rays_cast_total [1-9][0-9]*"));

  ScratchDir scratch;
  std::string report;
  ASSERT_TRUE(std::filesystem::exists(kPromtool)) << "install Debian's prometheus";
  EXPECT_EQ(RunWithInput(std::string(kPromtool) + " check metrics", text, &report, scratch.path()),
            0)
      << report;
  EXPECT_EQ(report.find("problem"), std::string::npos) << report;
}

// Prometheus's answer to an instant query: the first sample's value, NaN when empty.
double Query(const std::string& prometheus, const std::string& promql) {
  CURL* curl = curl_easy_init();
  char* escaped = curl_easy_escape(curl, promql.c_str(), static_cast<int>(promql.size()));
  const std::string url = "http://" + prometheus + "/api/v1/query?query=" + escaped;
  curl_free(escaped);
  curl_easy_cleanup(curl);
  const HttpResponse response = HttpGet(url);
  if (response.status != 200) return std::nan("");
  const nlohmann::json json = nlohmann::json::parse(response.body, nullptr, false);
  if (json.is_discarded() || json.value("status", "") != "success") return std::nan("");
  const auto& result = json["data"]["result"];
  if (!result.is_array() || result.empty()) return std::nan("");
  return std::stod(result[0]["value"][1].get<std::string>());
}

// Polls `promql` until `accept` holds (up to 30 s: a few scrapes); the last value.
template <typename Accept>
double QueryUntil(const std::string& prometheus, const std::string& promql, Accept accept) {
  double value = std::nan("");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < deadline) {
    value = Query(prometheus, promql);
    if (accept(value)) return value;
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  return value;
}

TEST_F(MetricsTest, RealPrometheusScrapesRatesAndQuantiles) {
  ASSERT_TRUE(std::filesystem::exists(kPrometheus)) << "install Debian's prometheus";
  ScratchDir scratch;
  const std::filesystem::path config =
      scratch.Write("prometheus.yml",
                    "global:\n  scrape_interval: 1s\n  evaluation_interval: 1s\n"
                    "scrape_configs:\n  - job_name: footfall\n    static_configs:\n"
                    "      - targets: ['" +
                        metrics_address_ + "']\n");
  const std::string prometheus = "127.0.0.1:" + std::to_string(FreePort());
  ChildProcess process(kPrometheus,
                       {"--config.file=" + config.string(),
                        "--storage.tsdb.path=" + (scratch.path() / "data").string(),
                        "--web.listen-address=" + prometheus, "--log.level=warn"},
                       scratch.path() / "prometheus.log");
  // Load while Prometheus scrapes: Correct calls, a few on an unknown level, and streams.
  Sent sent;
  std::atomic<bool> stop{false};
  std::thread load([&] {
    while (!stop.load()) {
      Correct(20, 10, "demo", &sent);
      Correct(1, 1, "no-such-level", &sent);
      Stream(20, 5, &sent);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  EXPECT_EQ(QueryUntil(prometheus, "up{job=\"footfall\"}", [](double v) { return v == 1.0; }), 1.0)
      << process.Output();
  const double correct_rate = QueryUntil(
      prometheus,
      "sum(rate(grpc_server_handled_total{grpc_method=\"Correct\",grpc_code=\"OK\"}[5s]))",
      [](double v) { return v > 0; });
  EXPECT_GT(correct_rate, 0.0) << process.Output();
  const double feet_rate = QueryUntil(prometheus, "sum(rate(footfall_feet_solved_total[5s]))",
                                      [](double v) { return v > 0; });
  EXPECT_GT(feet_rate, correct_rate * 20 - 1e-9);  // 20 feet per Correct call, plus streams
  const double p90_s = QueryUntil(
      prometheus,
      "histogram_quantile(0.9, sum by (le) (rate(footfall_frame_server_seconds_bucket[5s])))",
      [](double v) { return std::isfinite(v) && v > 0; });
  EXPECT_TRUE(std::isfinite(p90_s) && p90_s > 0 && p90_s < 10) << p90_s;
  const double handling_p50_s =
      QueryUntil(prometheus,
                 "histogram_quantile(0.5, sum by (le) (rate(grpc_server_handling_seconds_bucket{"
                 "grpc_method=\"Correct\"}[5s])))",
                 [](double v) { return std::isfinite(v) && v > 0; });
  EXPECT_TRUE(std::isfinite(handling_p50_s) && handling_p50_s > 0) << handling_p50_s;
  stop.store(true);
  load.join();
  // Once the load has stopped, the totals Prometheus holds equal what was sent.
  const double feet = QueryUntil(prometheus, "sum(footfall_feet_solved_total)",
                                 [&](double v) { return v == sent.feet; });
  EXPECT_EQ(feet, sent.feet);
  const double ok =
      QueryUntil(prometheus, "grpc_server_handled_total{grpc_method=\"Correct\",grpc_code=\"OK\"}",
                 [&](double v) { return v == sent.correct_ok; });
  EXPECT_EQ(ok, sent.correct_ok);
  const double not_found = QueryUntil(
      prometheus, "grpc_server_handled_total{grpc_method=\"Correct\",grpc_code=\"NOT_FOUND\"}",
      [&](double v) { return v == sent.correct_not_found; });
  EXPECT_EQ(not_found, sent.correct_not_found);
  const double frames = QueryUntil(prometheus, "footfall_frames_solved_total{rpc=\"stream\"}",
                                   [&](double v) { return v == sent.stream_frames; });
  EXPECT_EQ(frames, sent.stream_frames);

  // Every query of the Grafana dashboard (docker/grafana) is valid PromQL that finds series.
  std::ifstream dashboard_file(std::filesystem::path(FOOTFALL_SOURCE_DIR) /
                               "docker/grafana/footfall-dashboard.json");
  const nlohmann::json dashboard = nlohmann::json::parse(dashboard_file, nullptr, false);
  ASSERT_TRUE(dashboard.is_object());
  int queries = 0;
  for (const auto& panel : dashboard["panels"]) {
    for (const auto& target : panel["targets"]) {
      const std::string expr = target["expr"].get<std::string>();
      CURL* curl = curl_easy_init();
      char* escaped = curl_easy_escape(curl, expr.c_str(), static_cast<int>(expr.size()));
      const HttpResponse response =
          HttpGet("http://" + prometheus + "/api/v1/query?query=" + escaped);
      curl_free(escaped);
      curl_easy_cleanup(curl);
      EXPECT_EQ(response.status, 200) << expr << ": " << response.body;
      const nlohmann::json json = nlohmann::json::parse(response.body, nullptr, false);
      EXPECT_TRUE(json.is_object() && json["data"]["result"].size() > 0)
          << panel["title"] << ": " << expr << " finds nothing";
      ++queries;
    }
  }
  EXPECT_GT(queries, 10);
}

TEST_F(MetricsTest, MetricsOffServesNothingAndAMalformedAddressStopsTheServer) {
  // Without --metrics nothing listens for metrics; a bad --metrics address is refused at start.
  ServerProcess plain;
  ASSERT_FALSE(plain.address().empty());
  EXPECT_EQ(plain.log().find("metrics on"), std::string::npos);
  ScratchDir scratch;
  ChildProcess bad(BinDir() / "footfall-server",
                   {"--listen", "127.0.0.1:0", "--metrics", "127.0.0.1:notaport"},
                   scratch.path() / "bad.log");
  ASSERT_TRUE(bad.WaitFor(std::chrono::seconds(20)));
  EXPECT_NE(bad.Wait(), 0);
  EXPECT_THAT(bad.Output(), HasSubstr("--metrics '127.0.0.1:notaport': expected host:port"));
}

}  // namespace
}  // namespace footfall::testing

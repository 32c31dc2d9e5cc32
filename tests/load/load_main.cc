// footfall-load: an open-loop load generator for a footfall server.
//
//   footfall-load --server 127.0.0.1:50051 --streams 100 --characters 10 --rate-hz 60
//                 --duration-s 30 --json load.json
//   footfall-load --spawn ...          the server runs in this process, on 127.0.0.1:0
//
// N streams (one connection each, like N engine instances) x M characters per frame at F Hz for
// D seconds, after W seconds of warm-up (--warmup-s, default 1: sent, answered and counted like
// every frame, but their latencies are reported apart). One scheduler thread sends every
// stream's frames on a fixed timetable (stream i is offset by i/N of a period), whatever the
// answers do; latency is measured from the scheduled send time (no coordinated omission).
// Reports a latency histogram, achieved vs offered frame rate, the server's skipped frames and
// server_time_us, errors, and a progress line every second.
// --reload-every S re-uploads the level every S seconds while the load runs (a new version each
// time; answers report the version they were solved on).
// --silent-streams K adds K more streams (a connection each) that send frames of the same size at
// --silent-rate-hz and never read an answer (SilentStream: hung or hostile clients); they start
// --silent-lead-s before the measured streams, so that their windows are full by then. The
// report's latencies are the measured (reading) streams' only.
// Bounded: at most --max-frames frames in all, and W + D + the drain time.
// Exit code: 0; 1 when there were errors (or, with --strict, any frame not answered); 2 on setup
// failure.
#include <fmt/format.h>
#include <grpcpp/grpcpp.h>
#include <sys/prctl.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <queue>
#include <string>
#include <thread>
#include <vector>

#include "footfall/v1/level.grpc.pb.h"
#include "footfall/v1/placement.grpc.pb.h"
#include "server/level/demo_level.h"
#include "server/level/level_file.h"
#include "server/service/server.h"
#include "tests/bench/characters.h"
#include "tests/bench/echo_server.h"
#include "tests/bench/latency_stats.h"
#include "tests/bench/pose_frames.h"
#include "tests/load/level_client.h"
#include "tests/load/load_stream.h"

namespace footfall::load {
namespace {

using Json = nlohmann::ordered_json;

struct Options {
  std::string server;
  bool spawn = false;
  bool echo = false;  // the streams go to a raw gRPC echo server in this process instead
  size_t spawn_threads = 0;
  size_t streams = 10;
  size_t connections = 0;  // 0 = one per stream (like one engine instance per stream)
  size_t characters = 10;
  double rate_hz = 60.0;
  double duration_s = 10.0;
  double warmup_s = 1.0;  // first seconds of load, sent and counted but not in the latencies
  std::string form = "nested";
  std::string level_path;  // mesh to upload (default nav_test.obj, else the demo level)
  std::string level_id = "load";
  bool no_upload = false;  // use --level-id as the server already holds it
  double reload_every_s = 0.0;
  int probes = 0;
  std::string algorithm;
  uint64_t max_frames = 10'000'000;
  double drain_s = 5.0;
  size_t silent_streams = 0;
  double silent_rate_hz = 10.0;
  double silent_lead_s = 5.0;
  bool strict = false;
  bool quiet = false;
  std::string json_path;
};

std::vector<float> Merge(std::vector<std::vector<float>>& parts) {
  std::vector<float> all;
  for (auto& p : parts) all.insert(all.end(), p.begin(), p.end());
  return all;
}

bench::LatencySummary Summary(const std::vector<float>& samples) {
  return bench::Summarize(std::vector<double>(samples.begin(), samples.end()));
}

Json LatencyJson(const bench::LatencySummary& s) {
  return {{"p50", s.p50_us}, {"p90", s.p90_us},   {"p99", s.p99_us}, {"p99_9", s.p999_us},
          {"max", s.max_us}, {"mean", s.mean_us}, {"count", s.count}};
}

level::MeshData LoadMesh(const Options& options, std::string* name) {
  std::filesystem::path path = options.level_path;
  if (path.empty()) {
    const std::filesystem::path nav =
        std::filesystem::path(FOOTFALL_DATA_DIR) / "levels" / "nav_test.obj";
    if (std::filesystem::exists(nav)) path = nav;
  }
  if (path.empty()) {
    *name = "demo";
    return level::BuildDemoLevel();
  }
  auto mesh = level::LoadLevelFile(path, path.filename().string(), {});
  if (!mesh.ok()) {
    std::fprintf(stderr, "%s\n", mesh.status().message().c_str());
    std::exit(2);
  }
  *name = path.filename().string();
  return std::move(*mesh);
}

int Run(const Options& options) {
  if (options.spawn == !options.server.empty()) {
    std::fprintf(stderr, "give exactly one of --server ADDR and --spawn\n");
    return 2;
  }
  if (options.echo && (!options.spawn || options.reload_every_s > 0)) {
    std::fprintf(stderr, "--echo runs with --spawn and without --reload-every\n");
    return 2;
  }
  if (options.echo && options.silent_streams > 0) {
    std::fprintf(stderr, "--silent-streams goes to a footfall server, not with --echo\n");
    return 2;
  }
  if (options.no_upload && options.reload_every_s > 0) {
    std::fprintf(stderr, "--reload-every needs the level to upload (drop --no-upload)\n");
    return 2;
  }
  std::unique_ptr<service::Server> spawned;
  std::string address = options.server;
  if (options.spawn) {
    service::ServerOptions server_options;
    server_options.listen = "127.0.0.1:0";
    server_options.threads = options.spawn_threads;
    auto started = service::Server::Start(server_options);
    if (!started.ok()) {
      std::fprintf(stderr, "server: %s\n", started.status().message().c_str());
      return 2;
    }
    spawned = std::move(*started);
    address = spawned->address();
  }

  // The level: uploaded (and re-uploaded on --reload-every), or one the server holds.
  grpc::ChannelArguments control_args;
  control_args.SetMaxReceiveMessageSize(64 << 20);
  control_args.SetMaxSendMessageSize(64 << 20);
  const auto control =
      grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), control_args);
  auto levels = pb::LevelService::NewStub(control);
  level::MeshData mesh;
  std::string mesh_name = options.level_id;
  pb::LevelInfo info;
  if (!options.no_upload) {
    mesh = LoadMesh(options, &mesh_name);
    const grpc::Status status = UploadMesh(levels.get(), options.level_id, mesh, 60'000, &info);
    if (!status.ok()) {
      std::fprintf(stderr, "upload of %s to %s failed: %s\n", mesh_name.c_str(), address.c_str(),
                   status.error_message().c_str());
      return 2;
    }
  } else if (grpc::Status status = FindLevel(levels.get(), options.level_id, &info); !status.ok()) {
    std::fprintf(stderr, "%s: %s\n", address.c_str(), status.error_message().c_str());
    return 2;
  }

  // Characters on the level's walkable ground, found through the Raycast RPC.
  RemoteGround ground(levels.get(), options.level_id);
  const glm::vec3 bounds_min(info.bounds_min().x(), info.bounds_min().y(), info.bounds_min().z());
  const glm::vec3 bounds_max(info.bounds_max().x(), info.bounds_max().y(), info.bounds_max().z());
  const std::vector<bench::BenchCharacter> pool = bench::PlaceCharacters(
      ground, bounds_min, bounds_max, std::min<size_t>(options.streams * options.characters, 8192),
      7, 200'000);
  if (pool.empty()) {
    std::fprintf(stderr, "no walkable ground found on level '%s'\n", options.level_id.c_str());
    return 2;
  }

  // Streams, one connection each.
  const bench::WireForm form =
      options.form == "packed" ? bench::WireForm::kPacked : bench::WireForm::kNested;
  const uint64_t frames_per_stream = std::min<uint64_t>(
      static_cast<uint64_t>(std::floor((options.warmup_s + options.duration_s) * options.rate_hz)),
      options.max_frames / std::max<size_t>(options.streams, 1));
  std::vector<std::shared_ptr<grpc::Channel>> channels;
  // --echo: the same frames' sizes, the same streams and schedule, to the echo server instead.
  std::unique_ptr<bench::EchoServer> echo_server;
  if (options.echo) echo_server = std::make_unique<bench::EchoServer>();
  const std::string& stream_address = options.echo ? echo_server->address() : address;
  std::vector<std::unique_ptr<pb::FootPlacementService::Stub>> stubs;
  std::vector<std::unique_ptr<bench::Echo::Stub>> echo_stubs;
  std::vector<std::unique_ptr<Driver>> streams;
  std::vector<std::unique_ptr<pb::FootPlacementService::Stub>> silent_stubs_keep;
  size_t request_bytes = 0;
  const size_t connections =
      options.connections == 0 ? options.streams : std::min(options.connections, options.streams);
  for (size_t i = 0; i < connections; ++i) {
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(64 << 20);
    args.SetMaxSendMessageSize(64 << 20);
    args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);  // a connection of its own
    channels.push_back(
        grpc::CreateCustomChannel(stream_address, grpc::InsecureChannelCredentials(), args));
  }
  for (size_t i = 0; i < options.streams; ++i) {
    pb::PoseFrame frame;
    frame.set_level_id(options.level_id);
    bench::FillFrame(bench::Cycle(pool, options.characters, i * options.characters), form, &frame);
    if (options.probes > 0) frame.mutable_settings()->set_probe_count(options.probes);
    if (options.algorithm == "ankle") frame.mutable_settings()->set_algorithm(pb::ALGORITHM_ANKLE);
    if (options.algorithm == "toes") frame.mutable_settings()->set_algorithm(pb::ALGORITHM_TOES);
    request_bytes = frame.ByteSizeLong();
    if (options.echo) {
      echo_stubs.push_back(bench::Echo::NewStub(channels[i % connections]));
      streams.push_back(std::make_unique<LoadStream<EchoProtocol>>(
          echo_stubs.back().get(), bench::MakeEchoMessage(request_bytes), options.characters * 2,
          options.rate_hz));
    } else {
      stubs.push_back(pb::FootPlacementService::NewStub(channels[i % connections]));
      streams.push_back(std::make_unique<LoadStream<PlacementProtocol>>(
          stubs.back().get(), std::move(frame), options.characters * 2, options.rate_hz));
    }
  }
  // The silent streams: a connection each, the same frames, never reading.
  std::vector<std::shared_ptr<grpc::Channel>> silent_channels;
  std::vector<std::unique_ptr<SilentStream>> silent;
  for (size_t i = 0; i < options.silent_streams; ++i) {
    grpc::ChannelArguments args;
    args.SetMaxSendMessageSize(64 << 20);
    args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
    silent_channels.push_back(
        grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args));
    pb::PoseFrame frame;
    frame.set_level_id(options.level_id);
    bench::FillFrame(bench::Cycle(pool, options.characters, i * options.characters), form, &frame);
    silent_stubs_keep.push_back(pb::FootPlacementService::NewStub(silent_channels.back()));
    silent.push_back(std::make_unique<SilentStream>(silent_stubs_keep.back().get(),
                                                    std::move(frame), options.silent_rate_hz));
  }
  for (auto& s : silent) s->Start();
  std::atomic<bool> silent_sending{true};
  std::thread silent_sender;
  if (!silent.empty()) {
    silent_sender = std::thread([&] {
      const auto period = std::chrono::duration<double>(1.0 / options.silent_rate_hz);
      const Clock::time_point s0 = Clock::now();
      for (uint64_t frame_id = 1; silent_sending.load(); ++frame_id) {
        for (size_t i = 0; i < silent.size() && silent_sending.load(); ++i) {
          const double offset = static_cast<double>(i) / static_cast<double>(silent.size());
          std::this_thread::sleep_until(s0 +
                                        std::chrono::duration_cast<Clock::duration>(
                                            period * (static_cast<double>(frame_id - 1) + offset)));
          silent[i]->Send(frame_id);
        }
      }
    });
    std::fprintf(stderr,
                 "footfall-load: %zu silent streams (never reading) at %.1f Hz, %.1f s before "
                 "the measured ones\n",
                 silent.size(), options.silent_rate_hz, options.silent_lead_s);
    std::this_thread::sleep_for(std::chrono::duration<double>(options.silent_lead_s));
  }

  for (auto& s : streams) s->Start();
  for (auto& c : channels)
    c->WaitForConnected(std::chrono::system_clock::now() + std::chrono::seconds(10));

  std::fprintf(stderr,
               "footfall-load: %s, level '%s' (%s, %llu triangles), %zu streams x %zu characters "
               "(%s, %zu B/frame) at %.1f Hz for %.1f s after a %.1f s warm-up: %llu frames per "
               "stream\n",
               address.c_str(), options.level_id.c_str(), mesh_name.c_str(),
               static_cast<unsigned long long>(info.triangle_count()), options.streams,
               options.characters, options.form.c_str(), request_bytes, options.rate_hz,
               options.duration_s, options.warmup_s,
               static_cast<unsigned long long>(frames_per_stream));

  const Clock::time_point t0 = Clock::now() + std::chrono::milliseconds(100);
  const Clock::time_point measure_from = t0 + std::chrono::duration_cast<Clock::duration>(
                                                  std::chrono::duration<double>(options.warmup_s));
  const Clock::time_point t_end =
      measure_from + std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(options.duration_s));
  for (auto& s : streams) s->set_measure_from(measure_from);
  std::atomic<bool> sending{true};

  // Reloads: re-upload the same mesh every --reload-every seconds.
  std::vector<double> reload_ms;
  uint64_t reload_errors = 0;
  std::thread reloader;
  if (options.reload_every_s > 0) {
    reloader = std::thread([&] {
      const auto every = std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double>(options.reload_every_s));
      for (Clock::time_point next = t0 + every; next < t_end; next += every) {
        while (Clock::now() < next && sending.load()) {
          std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
        if (!sending.load()) break;
        pb::LevelInfo reloaded;
        const Clock::time_point start = Clock::now();
        const grpc::Status status =
            UploadMesh(levels.get(), options.level_id, mesh, 60'000, &reloaded);
        reload_ms.push_back(
            std::chrono::duration<double, std::milli>(Clock::now() - start).count());
        if (!status.ok()) {
          ++reload_errors;
          std::fprintf(stderr, "reload failed: %s\n", status.error_message().c_str());
        }
      }
    });
  }

  // Progress, once a second: the last second's latencies and rates.
  std::vector<std::vector<float>> latency(streams.size()), server_us(streams.size()),
      send_lag(streams.size()), warmup_latency(streams.size());
  std::mutex samples_mutex;
  const auto take_all = [&](std::vector<float>* interval_latency) {
    std::lock_guard lock(samples_mutex);
    for (size_t i = 0; i < streams.size(); ++i) {
      const size_t before = latency[i].size();
      const size_t warmup_before = warmup_latency[i].size();
      streams[i]->TakeSamples(&latency[i], &server_us[i], &send_lag[i], &warmup_latency[i]);
      if (interval_latency != nullptr) {
        interval_latency->insert(interval_latency->end(), latency[i].begin() + before,
                                 latency[i].end());
        interval_latency->insert(interval_latency->end(), warmup_latency[i].begin() + warmup_before,
                                 warmup_latency[i].end());
      }
    }
  };
  const auto sum_totals = [&] {
    StreamTotals sum;
    for (const auto& s : streams) {
      const StreamTotals t = s->totals();
      sum.sent += t.sent;
      sum.answered += t.answered;
      sum.skipped += t.skipped;
      sum.frame_errors += t.frame_errors;
      sum.character_errors += t.character_errors;
      sum.wrong_feet += t.wrong_feet;
      sum.unmatched += t.unmatched;
      sum.queue_overflow += t.queue_overflow;
      sum.write_failures += t.write_failures;
      sum.max_level_version = std::max(sum.max_level_version, t.max_level_version);
      if (t.min_level_version != 0 &&
          (sum.min_level_version == 0 || t.min_level_version < sum.min_level_version)) {
        sum.min_level_version = t.min_level_version;
      }
    }
    return sum;
  };
  std::atomic<bool> progress_running{true};
  std::thread progress([&] {
    StreamTotals last;
    for (int second = 1; progress_running.load(); ++second) {
      const Clock::time_point wake = t0 + std::chrono::seconds(second);
      while (Clock::now() < wake && progress_running.load()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      if (!progress_running.load()) break;
      std::vector<float> interval;
      take_all(&interval);
      const StreamTotals now = sum_totals();
      const bench::LatencySummary s = Summary(interval);
      if (!options.quiet) {
        std::fprintf(stderr,
                     "[%3ds] sent %6llu/s answered %6llu/s skipped %llu errors %llu  latency p50 "
                     "%.0f us p99 %.0f us max %.0f us  level v%llu\n",
                     second, static_cast<unsigned long long>(now.sent - last.sent),
                     static_cast<unsigned long long>(now.answered - last.answered),
                     static_cast<unsigned long long>(now.skipped - last.skipped),
                     static_cast<unsigned long long>(now.frame_errors + now.character_errors +
                                                     now.wrong_feet + now.unmatched +
                                                     now.write_failures + now.queue_overflow),
                     s.p50_us, s.p99_us, s.max_us,
                     static_cast<unsigned long long>(now.max_level_version));
      }
      last = now;
    }
  });

  // The timetable: every stream's next send, earliest first.
  {
    prctl(PR_SET_TIMERSLACK, 1UL);  // wake within microseconds, not the default 50 us
    const auto period = std::chrono::duration<double>(1.0 / options.rate_hz);
    struct Due {
      Clock::time_point at;
      size_t stream;
      uint64_t frame_id;
      bool operator>(const Due& other) const { return at > other.at; }
    };
    std::priority_queue<Due, std::vector<Due>, std::greater<>> due;
    const auto at = [&](size_t stream, uint64_t frame_id) {
      const double offset = static_cast<double>(stream) / static_cast<double>(streams.size());
      return t0 + std::chrono::duration_cast<Clock::duration>(
                      period * (static_cast<double>(frame_id - 1) + offset));
    };
    if (frames_per_stream > 0) {
      for (size_t i = 0; i < streams.size(); ++i) due.push({at(i, 1), i, 1});
    }
    while (!due.empty()) {
      const Due next = due.top();
      due.pop();
      std::this_thread::sleep_until(next.at);
      streams[next.stream]->Send(next.frame_id, next.at);
      if (next.frame_id < frames_per_stream) {
        due.push({at(next.stream, next.frame_id + 1), next.stream, next.frame_id + 1});
      }
    }
  }
  const Clock::time_point sending_done = Clock::now();
  sending.store(false);
  for (auto& s : streams) s->Close();
  uint64_t stream_errors = 0;
  std::vector<std::string> stream_messages;
  const Clock::time_point drain_deadline =
      Clock::now() +
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.drain_s));
  for (auto& s : streams) {
    const grpc::Status status = s->Wait(drain_deadline);
    if (!status.ok()) {
      ++stream_errors;
      if (stream_messages.size() < 5) {
        stream_messages.push_back(
            fmt::format("{}: {}", static_cast<int>(status.error_code()), status.error_message()));
      }
    }
  }
  const double elapsed_s = std::chrono::duration<double>(sending_done - t0).count();
  silent_sending.store(false);
  if (silent_sender.joinable()) silent_sender.join();
  SilentStream::Totals silent_totals;
  size_t silent_held_streams = 0, silent_unended = 0;
  for (auto& s : silent) {
    const SilentStream::Totals t = s->totals();
    silent_totals.sent += t.sent;
    silent_totals.held += t.held;
    silent_totals.failed += t.failed;
    silent_held_streams += t.held > 0;
    if (!s->Stop(Clock::now() + std::chrono::seconds(5))) {
      ++silent_unended;
      s.release();  // still gRPC's; the process exits
    }
  }
  progress_running.store(false);
  progress.join();
  if (reloader.joinable()) reloader.join();
  take_all(nullptr);
  const StreamTotals totals = sum_totals();
  const uint64_t unanswered = totals.sent > totals.answered + totals.skipped
                                  ? totals.sent - totals.answered - totals.skipped
                                  : 0;
  const uint64_t errors = stream_errors + totals.frame_errors + totals.character_errors +
                          totals.wrong_feet + totals.unmatched + totals.write_failures +
                          totals.queue_overflow + reload_errors + ground.failures() +
                          silent_unended;  // a cancelled silent stream must end
  const bench::LatencySummary lat = Summary(Merge(latency));
  const bench::LatencySummary srv = Summary(Merge(server_us));
  const bench::LatencySummary lag = Summary(Merge(send_lag));
  const bench::LatencySummary warmup = Summary(Merge(warmup_latency));
  const double offered_hz = static_cast<double>(options.streams) * options.rate_hz;
  const double sent_hz = static_cast<double>(totals.sent) / std::max(elapsed_s, 1e-9);
  const double answered_hz = static_cast<double>(totals.answered) / std::max(elapsed_s, 1e-9);

  fmt::print("\nfootfall-load: {} streams x {} characters ({}) at {} Hz for {:.1f} s against {}\n",
             options.streams, options.characters, options.form, options.rate_hz, elapsed_s,
             options.echo    ? "a raw gRPC echo server in this process"
             : options.spawn ? "an in-process server"
                             : address);
  fmt::print(
      "  frames: offered {:.0f}/s, sent {:.0f}/s, answered {:.0f}/s; sent {}, answered {}, "
      "skipped by the server {}, unanswered {}\n",
      offered_hz, sent_hz, answered_hz, totals.sent, totals.answered, totals.skipped, unanswered);
  fmt::print(
      "  latency from scheduled send (us): p50 {:.0f}  p90 {:.0f}  p99 {:.0f}  p99.9 {:.0f}  "
      "max {:.0f}  ({} samples)\n",
      lat.p50_us, lat.p90_us, lat.p99_us, lat.p999_us, lat.max_us, lat.count);
  if (warmup.count > 0) {
    fmt::print(
        "  warm-up, the first {:.1f} s (not in the latency above): p50 {:.0f}  p99 {:.0f}  max "
        "{:.0f}  ({} samples)\n",
        options.warmup_s, warmup.p50_us, warmup.p99_us, warmup.max_us, warmup.count);
  }
  if (options.echo) {
    fmt::print("  send lag p99 {:.0f} us (an echo has no server time)\n", lag.p99_us);
  } else {
    fmt::print(
        "  server time per frame (us): p50 {:.0f}  p99 {:.0f}  max {:.0f}; send lag p99 {:.0f} "
        "us\n",
        srv.p50_us, srv.p99_us, srv.max_us, lag.p99_us);
  }
  fmt::print(
      "  errors {} (streams {}, frames {}, characters {}, wrong feet {}, unmatched frame ids {}, "
      "write {}, queue overflow {}, reloads {})\n",
      errors, stream_errors, totals.frame_errors, totals.character_errors, totals.wrong_feet,
      totals.unmatched, totals.write_failures, totals.queue_overflow, reload_errors);
  for (const std::string& m : stream_messages) fmt::print("    stream: {}\n", m);
  if (!silent.empty()) {
    fmt::print(
        "  silent streams (never read): {} at {} Hz: frames sent {}, held back {} (the write "
        "before them still in flight; in {} of the streams), write failures {}, not ended {}\n",
        silent.size(), options.silent_rate_hz, silent_totals.sent, silent_totals.held,
        silent_held_streams, silent_totals.failed, silent_unended);
  }
  if (options.reload_every_s > 0) {
    const bench::LatencySummary r =
        bench::Summarize(std::vector<double>(reload_ms.begin(), reload_ms.end()));
    fmt::print("  reloads: {} (p50 {:.1f} ms, max {:.1f} ms), answers saw level versions {}..{}\n",
               reload_ms.size(), r.p50_us, r.max_us, totals.min_level_version,
               totals.max_level_version);
  }

  if (!options.json_path.empty()) {
    Json j;
    j["config"] = {{"server", options.echo    ? "raw gRPC echo, in-process"
                              : options.spawn ? "spawned in-process"
                                              : address},
                   {"streams", options.streams},
                   {"connections", connections},
                   {"characters", options.characters},
                   {"form", options.form},
                   {"rate_hz", options.rate_hz},
                   {"duration_s", options.duration_s},
                   {"warmup_s", options.warmup_s},
                   {"level_id", options.level_id},
                   {"level", mesh_name},
                   {"triangles", info.triangle_count()},
                   {"request_bytes", request_bytes},
                   {"reload_every_s", options.reload_every_s},
                   {"silent_streams", options.silent_streams},
                   {"silent_rate_hz", options.silent_rate_hz}};
    j["silent"] = {{"sent", silent_totals.sent},
                   {"held", silent_totals.held},
                   {"streams_held", silent_held_streams},
                   {"write_failures", silent_totals.failed}};
    j["offered_frames_per_s"] = offered_hz;
    j["sent_frames_per_s"] = sent_hz;
    j["answered_frames_per_s"] = answered_hz;
    j["frames"] = {{"sent", totals.sent},
                   {"answered", totals.answered},
                   {"skipped", totals.skipped},
                   {"unanswered", unanswered}};
    j["latency_us"] = LatencyJson(lat);
    j["warmup_latency_us"] = LatencyJson(warmup);
    j["server_time_us"] = LatencyJson(srv);
    j["send_lag_us"] = LatencyJson(lag);
    j["errors"] = {{"total", errors},
                   {"streams", stream_errors},
                   {"frames", totals.frame_errors},
                   {"characters", totals.character_errors},
                   {"wrong_feet", totals.wrong_feet},
                   {"unmatched_frame_ids", totals.unmatched},
                   {"writes", totals.write_failures},
                   {"queue_overflow", totals.queue_overflow},
                   {"reloads", reload_errors},
                   {"messages", stream_messages}};
    const bench::LatencySummary r =
        bench::Summarize(std::vector<double>(reload_ms.begin(), reload_ms.end()));
    j["reloads"] = {{"count", reload_ms.size()},
                    {"upload_ms_p50", r.p50_us},
                    {"upload_ms_max", r.max_us},
                    {"level_version_min", totals.min_level_version},
                    {"level_version_max", totals.max_level_version}};
    std::ofstream(options.json_path) << j.dump(2) << "\n";
  }
  if (spawned) spawned->Shutdown();
  // A stream that never ended still belongs to gRPC: leave it (the process exits).
  for (auto& s : streams) {
    if (!s->finished()) s.release();
  }
  if (errors > 0) return 1;
  if (options.strict && (unanswered > 0 || totals.skipped > 0 || totals.sent == 0)) return 1;
  return 0;
}

}  // namespace
}  // namespace footfall::load

int main(int argc, char** argv) {
  footfall::load::Options o;
  CLI::App app{"footfall-load: open-loop load on a footfall server"};
  auto* server =
      app.add_option("--server", o.server, "host:port or unix:/path of a running server");
  app.add_flag("--spawn", o.spawn, "start a server in this process on 127.0.0.1:0")
      ->excludes(server);
  app.add_flag("--echo", o.echo,
               "with --spawn: the same streams and frame sizes to a raw gRPC echo server in this "
               "process (the transport's floor under this load)");
  app.add_option("--spawn-threads", o.spawn_threads,
                 "worker threads of the spawned server (0 = all cores)");
  app.add_option("--streams", o.streams, "concurrent streams (N)")
      ->check(CLI::Range(1, 2000))
      ->capture_default_str();
  app.add_option("--connections", o.connections,
                 "TCP connections the streams share (0 = one per stream)");
  app.add_option("--characters", o.characters, "characters per frame (M)")
      ->check(CLI::Range(1, 20000))
      ->capture_default_str();
  app.add_option("--rate-hz", o.rate_hz, "frames per second per stream (F)")
      ->check(CLI::Range(0.1, 1000.0))
      ->capture_default_str();
  app.add_option("--duration-s", o.duration_s, "seconds of load (D)")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  app.add_option("--warmup-s", o.warmup_s,
                 "seconds of load before D whose latencies are reported apart (connections "
                 "opening)")
      ->check(CLI::Range(0.0, 60.0))
      ->capture_default_str();
  app.add_option("--form", o.form, "nested or packed frames")
      ->check(CLI::IsMember({"nested", "packed"}))
      ->capture_default_str();
  app.add_option(
      "--level", o.level_path,
      "mesh to upload (default nav_test.obj from FOOTFALL_DATA_DIR, else the demo level)");
  app.add_option("--level-id", o.level_id, "level id to upload as (or to use, with --no-upload)")
      ->capture_default_str();
  app.add_flag("--no-upload", o.no_upload, "use --level-id as the server holds it (e.g. demo)");
  app.add_option("--reload-every", o.reload_every_s,
                 "re-upload the level every S seconds during the load (0 = never)")
      ->check(CLI::Range(0.0, 3600.0));
  app.add_option("--silent-streams", o.silent_streams,
                 "more streams (a connection each) that send frames and never read an answer")
      ->check(CLI::Range(0, 5000));
  app.add_option("--silent-rate-hz", o.silent_rate_hz, "frames per second per silent stream")
      ->check(CLI::Range(0.1, 1000.0))
      ->capture_default_str();
  app.add_option("--silent-lead-s", o.silent_lead_s,
                 "seconds the silent streams send before the measured ones start")
      ->check(CLI::Range(0.0, 600.0))
      ->capture_default_str();
  app.add_option("--probes", o.probes, "probe_count for the frames (default: the server's)")
      ->check(CLI::IsMember({1, 3, 5}));
  app.add_option("--algorithm", o.algorithm, "ankle or toes (default: the server's)")
      ->check(CLI::IsMember({"ankle", "toes"}));
  app.add_option("--max-frames", o.max_frames, "bound on frames sent in all")
      ->capture_default_str();
  app.add_option("--drain-s", o.drain_s, "seconds to wait for the last answers")
      ->capture_default_str();
  app.add_flag("--strict", o.strict,
               "exit 1 unless every frame was answered (none skipped or lost)");
  app.add_flag("--quiet", o.quiet, "no progress lines");
  app.add_option("--json", o.json_path, "write the report as JSON to this file");
  CLI11_PARSE(app, argc, argv);
  return footfall::load::Run(o);
}

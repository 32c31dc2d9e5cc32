// footfall-bench: one run, one machine, every figure beside the limit it is compared with.
//
//   echo_rtt_us     raw gRPC bidi echo (tests/bench/echo_server.h) of as many bytes as a
//                   one-character PoseFrame: the floor of a round trip on this machine
//   stream_rtt_us   StreamCorrections ping-pong, one character, the real server (in-process,
//                   127.0.0.1:0), interleaved with the echo in rounds so both see the same noise
//   batch           ping-pong with 1 .. 5000 characters per frame, nested and packed
//   solver          core::SolveCharacter in-process (no network) per algorithm and probe count,
//                   beside raw Embree tracing exactly the rays the solver cast (recorded)
//   embree, bullet  the same foot rays on the same mesh: rtcIntersect1, rtcIntersect8 packets,
//                   Bullet's btCollisionWorld::rayTest on a btBvhTriangleMeshShape
//   level_build     generated terrains of 10k .. 4M triangles: build time and resident memory
//   moving          moving ground: 100 parts recommitted + 1,000 characters solved, against the
//                   same frame on static ground; the memory of a level with 1,000 parts
//   machine         CPU, cores, library versions
// Rates are medians of repeated passes; latencies are percentiles of every round trip. The
// process exits 1 when any frame was not answered cleanly (the smoke test relies on it).
#include <arpa/inet.h>
#include <fmt/format.h>
#include <google/protobuf/arena.h>
#include <grpcpp/grpcpp.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <tuple>
#include <utility>
#include <vector>

#include "footfall/bench/echo.grpc.pb.h"
#include "footfall/v1/placement.grpc.pb.h"
#include "server/core/solver.h"
#include "server/level/demo_level.h"
#include "server/level/embree_device.h"
#include "server/level/level.h"
#include "server/level/level_file.h"
#include "server/observe/metrics_endpoint.h"
#include "server/observe/viewer_server.h"
#include "server/service/frame_solver.h"
#include "server/service/proto_convert.h"
#include "server/service/server.h"
#include "server/service/worker_pool.h"
#include "tests/bench/bullet_scene.h"
#include "tests/bench/characters.h"
#include "tests/bench/echo_server.h"
#include "tests/bench/latency_stats.h"
#include "tests/bench/machine_info.h"
#include "tests/bench/moving_bench.h"
#include "tests/bench/pose_frames.h"
#include "tests/bench/raw_embree.h"
#include "tests/bench/terrain.h"

namespace footfall::bench {
namespace {

namespace pb = ::footfall::v1;
using Clock = std::chrono::steady_clock;
using Json = nlohmann::ordered_json;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Wall-clock seconds of f(): latencies and multi-threaded work (level builds).
template <typename F>
double TimeSeconds(F&& f) {
  const Clock::time_point start = Clock::now();
  f();
  return SecondsSince(start);
}

double ThreadCpuNow() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// CPU seconds this thread spent in f(): the single-threaded rates (rays, solver, codec). On a
// machine shared with other work, time spent descheduled does not count against them.
template <typename F>
double CpuSeconds(F&& f) {
  const double start = ThreadCpuNow();
  f();
  return ThreadCpuNow() - start;
}

struct Options {
  std::string json_path;
  bool quick = false;
  std::string level_path;
  int probes = 0;                     // batch / stream settings; 0 = the server's default
  std::string algorithm;              // "ankle" / "toes"; empty = the server's default
  size_t server_threads = 0;          // 0 = hardware concurrency
  std::vector<std::string> only;      // sections to run (rays, solver, network, build); empty = all
  int observe_rounds = 31;            // ABAB rounds of the observe section
  bool observe_callgrind = false;     // also count the server's instructions under callgrind
  std::string observe_server;         // footfall-server to count (default: beside the bench)
  std::string observe_callgrind_dir;  // keep the callgrind dumps there (callgrind_annotate)
  bool Runs(const std::string& section) const {
    return only.empty() || std::find(only.begin(), only.end(), section) != only.end();
  }
};

// Everything one run measures on: the mesh, its Level, raw Embree and Bullet on the same mesh,
// and the characters standing on it.
struct Workload {
  level::EmbreeDevice device;
  std::string level_name;
  level::MeshData mesh;
  std::shared_ptr<const level::Level> level;
  std::unique_ptr<RawEmbreeScene> raw;
  // Built with the Level's scene flags (server/level/level.cc kSceneFlags: robust).
  std::unique_ptr<RawEmbreeScene> raw_level_flags;
  std::vector<BenchCharacter> pool;  // at least 5000 (cycled when the level has less room)
};

void LoadWorkload(const Options& options, Workload* w) {
  std::filesystem::path path = options.level_path;
  if (path.empty()) {
    const std::filesystem::path nav =
        std::filesystem::path(FOOTFALL_DATA_DIR) / "levels" / "nav_test.obj";
    if (std::filesystem::exists(nav)) path = nav;
  }
  if (path.empty()) {
    std::fprintf(stderr, "NOTE: no --level and no nav_test.obj: benchmarking the demo level\n");
    w->mesh = level::BuildDemoLevel();
    w->level_name = "demo";
  } else {
    auto mesh = level::LoadLevelFile(path, path.filename().string(), {});
    if (!mesh.ok()) {
      std::fprintf(stderr, "%s\n", mesh.status().message().c_str());
      std::exit(2);
    }
    w->mesh = std::move(*mesh);
    w->level_name = path.filename().string();
  }
  auto built = level::Level::Build(w->device, w->mesh, level::AssignLayers(w->mesh, {}), "bench", 1,
                                   w->level_name);
  if (!built.ok()) {
    std::fprintf(stderr, "%s\n", built.status().message().c_str());
    std::exit(2);
  }
  w->level = *built;
  w->raw = std::make_unique<RawEmbreeScene>(w->device.get(), w->mesh);
  w->raw_level_flags =
      std::make_unique<RawEmbreeScene>(w->device.get(), w->mesh, int{RTC_SCENE_FLAG_ROBUST});
  const level::LevelInfo& info = w->level->info();
  std::vector<BenchCharacter> placed =
      PlaceCharacters(*w->level, info.bounds_min, info.bounds_max, 8192);
  if (placed.empty()) {
    std::fprintf(stderr, "%s: no walkable ground found for characters\n", w->level_name.c_str());
    std::exit(2);
  }
  w->pool = placed.size() >= 5000 ? std::move(placed) : Cycle(placed, 5000);
}

// The rays a 1-probe toes solver casts for the feet: straight down from ray_start_above_m above
// each toe base to ray_length_below_m below it.
std::vector<core::GroundRay> FootRays(std::span<const BenchCharacter> characters) {
  const core::SolverSettings defaults;
  std::vector<core::GroundRay> rays;
  for (const BenchCharacter& c : characters) {
    for (const BenchFoot& f : c.feet) {
      core::GroundRay ray;
      ray.origin = f.toe_position + glm::vec3(0.0f, defaults.ray_start_above_m, 0.0f);
      ray.max_distance_m = defaults.ray_start_above_m + defaults.ray_length_below_m;
      rays.push_back(ray);
    }
  }
  return rays;
}

// ---------------------------------------------------------------------------------------------
// Rays: raw Embree, footfall's Level wrapper, Bullet.

struct RayFigures {
  size_t rays = 0;
  double embree1_rays_per_s = 0, embree8_rays_per_s = 0, level_rays_per_s = 0;
  double bullet_rays_per_s = 0;
  double embree8_level_flags_rays_per_s = 0;  // packets on a scene built like the Level's
  double embree1_over_bullet = 0, embree8_over_bullet = 0;  // medians of per-pass ratios
  uint64_t embree_hits = 0, bullet_hits = 0;
};

RayFigures MeasureRays(const Workload& w, const Options& options) {
  std::vector<core::GroundRay> rays = FootRays(w.pool);
  if (options.quick && rays.size() > 4096) rays.resize(4096);
  BulletScene bullet(w.mesh);
  std::vector<core::GroundHit> hits(64);
  RayFigures out;
  out.rays = rays.size();
  std::vector<double> e1, e8, e8f, lv, bt, r1, r8;
  const int passes = options.quick ? 3 : 9;
  const double n = static_cast<double>(rays.size());
  for (int pass = 0; pass < passes; ++pass) {
    const double t1 = CpuSeconds([&] { out.embree_hits = w.raw->Intersect1(rays); });
    const double t8 = CpuSeconds([&] { w.raw->Intersect8(rays); });
    const double t8f = CpuSeconds([&] { w.raw_level_flags->Intersect8(rays); });
    const double tl = CpuSeconds([&] {
      for (size_t b = 0; b < rays.size(); b += 64) {
        const size_t count = std::min<size_t>(64, rays.size() - b);
        w.level->CastRays(std::span(rays).subspan(b, count), std::span(hits).first(count));
      }
    });
    const double tb = CpuSeconds([&] { out.bullet_hits = bullet.RayTest(rays); });
    e1.push_back(n / t1);
    e8.push_back(n / t8);
    e8f.push_back(n / t8f);
    lv.push_back(n / tl);
    bt.push_back(n / tb);
    r1.push_back(tb / t1);
    r8.push_back(tb / t8);
  }
  out.embree1_rays_per_s = Median(e1);
  out.embree8_rays_per_s = Median(e8);
  out.embree8_level_flags_rays_per_s = Median(e8f);
  out.level_rays_per_s = Median(lv);
  out.bullet_rays_per_s = Median(bt);
  out.embree1_over_bullet = Median(r1);
  out.embree8_over_bullet = Median(r8);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Solver, in-process.

// Passes every call on and keeps a copy of the rays, so raw Embree can trace exactly what the
// solver traced, in the same batches.
class RecordingGround final : public core::GroundQuery {
 public:
  explicit RecordingGround(const core::GroundQuery& inner) : inner_(inner) {}
  void CastRays(std::span<const core::GroundRay> rays,
                std::span<core::GroundHit> hits) const override {
    rays_.insert(rays_.end(), rays.begin(), rays.end());
    batches_.push_back(rays.size());
    inner_.CastRays(rays, hits);
  }
  const std::vector<core::GroundRay>& rays() const { return rays_; }
  const std::vector<size_t>& batches() const { return batches_; }

 private:
  const core::GroundQuery& inner_;
  mutable std::vector<core::GroundRay> rays_;
  mutable std::vector<size_t> batches_;
};

struct SolverFigures {
  std::string algorithm;
  uint32_t probes = 0;
  bool stateful = false;
  double feet_per_s = 0;
  double rays_per_foot = 0;
  double solver_rays_per_s = 0;   // rays the solver cast / solver time
  double raw_rays_per_s = 0;      // raw Embree on the same rays: best of 1-by-1 and packets
  double solver_over_embree = 0;  // median of per-pass solver_rays_per_s / raw_rays_per_s
  // The same against raw Embree on a scene built with the Level's flags (robust): what
  // the solver adds on top of the rays it casts through the Level's BVH.
  double raw_level_flags_rays_per_s = 0;
  double solver_over_embree_level_flags = 0;
  double raw1_rays_per_s = 0, raw8_rays_per_s = 0;  // the two raw variants, default scene
};

SolverFigures MeasureSolver(const Workload& w, const Options& options, core::Algorithm algorithm,
                            uint32_t probes, bool stateful) {
  SolverFigures out;
  out.algorithm = algorithm == core::Algorithm::kAnkle ? "ankle" : "toes";
  out.probes = probes;
  out.stateful = stateful;
  core::SolverSettings settings;
  settings.algorithm = algorithm;
  settings.probe_count = probes;
  const size_t count = options.quick ? 1000 : 4096;
  CoreCharacters characters = ToCore(std::span(w.pool).first(std::min(count, w.pool.size())));
  std::vector<core::CharacterState> states(characters.characters.size());
  core::CharacterOutput output;
  double time_s = 0.0;
  const auto solve_all = [&](const core::GroundQuery& ground) {
    for (size_t i = 0; i < characters.characters.size(); ++i) {
      core::CharacterInput& input = characters.characters[i];
      input.time_s = time_s;
      core::SolveCharacter(ground, settings, input, stateful ? &states[i] : nullptr, &output);
    }
    time_s += 1.0 / 60.0;
  };
  RecordingGround recording(*w.level);
  solve_all(recording);  // also warms the caches and sizes every buffer
  const std::vector<core::GroundRay>& rays = recording.rays();
  const double feet = static_cast<double>(characters.foot_count());
  const double ray_count = static_cast<double>(rays.size());
  out.rays_per_foot = ray_count / feet;
  std::vector<double> feet_rates, solver_ray_rates, raw_rates, ratios, raw_flags_rates,
      flags_ratios, raw1_rates, raw8_rates;
  const int passes = options.quick ? 3 : 7;
  for (int pass = 0; pass < passes; ++pass) {
    const double ts = CpuSeconds([&] { solve_all(*w.level); });
    const double t8 = CpuSeconds([&] {
      size_t begin = 0;
      for (size_t batch : recording.batches()) {
        w.raw->Intersect8(std::span(rays).subspan(begin, batch));
        begin += batch;
      }
    });
    const double t1 = CpuSeconds([&] { w.raw->Intersect1(rays); });
    const double t8f = CpuSeconds([&] {
      size_t begin = 0;
      for (size_t batch : recording.batches()) {
        w.raw_level_flags->Intersect8(std::span(rays).subspan(begin, batch));
        begin += batch;
      }
    });
    const double t1f = CpuSeconds([&] { w.raw_level_flags->Intersect1(rays); });
    const double raw = ray_count / std::min(t1, t8);
    raw1_rates.push_back(ray_count / t1);
    raw8_rates.push_back(ray_count / t8);
    const double raw_flags = ray_count / std::min(t1f, t8f);
    raw_flags_rates.push_back(raw_flags);
    flags_ratios.push_back(ray_count / ts / raw_flags);
    feet_rates.push_back(feet / ts);
    solver_ray_rates.push_back(ray_count / ts);
    raw_rates.push_back(raw);
    ratios.push_back(ray_count / ts / raw);
  }
  out.feet_per_s = Median(feet_rates);
  out.solver_rays_per_s = Median(solver_ray_rates);
  out.raw_rays_per_s = Median(raw_rates);
  out.solver_over_embree = Median(ratios);
  out.raw_level_flags_rays_per_s = Median(raw_flags_rates);
  out.solver_over_embree_level_flags = Median(flags_ratios);
  out.raw1_rays_per_s = Median(raw1_rates);
  out.raw8_rays_per_s = Median(raw8_rates);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Network: echo, one-character stream, batch sweep.

std::shared_ptr<grpc::Channel> MakeChannel(const std::string& address) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  args.SetMaxSendMessageSize(64 << 20);
  // A connection of its own (gRPC otherwise shares one between channels to one address).
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  return grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args);
}

// One StreamCorrections stream driven as a ping-pong: write a frame, read its answer.
class CorrectionStream {
 public:
  explicit CorrectionStream(const std::shared_ptr<grpc::Channel>& channel)
      : stub_(pb::FootPlacementService::NewStub(channel)),
        stream_(stub_->StreamCorrections(&context_)) {}

  // Sends `frame` with the next frame id; true when it was answered cleanly (same frame id, every
  // foot, no error). `rtt_us` is the write-to-answer time.
  bool RoundTrip(pb::PoseFrame* frame, size_t feet, double* rtt_us) {
    ++frame_id_;
    frame->set_frame_id(frame_id_);
    frame->set_time_s(static_cast<double>(frame_id_) / 60.0);
    const Clock::time_point start = Clock::now();
    if (!stream_->Write(*frame) || !stream_->Read(&answer_)) return false;
    *rtt_us = std::chrono::duration<double, std::micro>(Clock::now() - start).count();
    return answer_.frame_id() == frame_id_ && AnswerErrors(answer_) == 0 &&
           AnsweredFeet(answer_) == feet;
  }
  const pb::CorrectionFrame& answer() const { return answer_; }

  grpc::Status Close() {
    stream_->WritesDone();
    return stream_->Finish();
  }

 private:
  std::unique_ptr<pb::FootPlacementService::Stub> stub_;
  grpc::ClientContext context_;
  std::unique_ptr<grpc::ClientReaderWriter<pb::PoseFrame, pb::CorrectionFrame>> stream_;
  pb::CorrectionFrame answer_;
  uint64_t frame_id_ = 0;
};

class EchoStream {
 public:
  explicit EchoStream(const std::shared_ptr<grpc::Channel>& channel)
      : stub_(Echo::NewStub(channel)), stream_(stub_->Stream(&context_)) {}

  bool RoundTrip(const EchoMessage& message, double* rtt_us) {
    const Clock::time_point start = Clock::now();
    if (!stream_->Write(message) || !stream_->Read(&reply_)) return false;
    *rtt_us = std::chrono::duration<double, std::micro>(Clock::now() - start).count();
    return reply_.payload().size() == message.payload().size();
  }

  grpc::Status Close() {
    stream_->WritesDone();
    return stream_->Finish();
  }

 private:
  std::unique_ptr<Echo::Stub> stub_;
  grpc::ClientContext context_;
  std::unique_ptr<grpc::ClientReaderWriter<EchoMessage, EchoMessage>> stream_;
  EchoMessage reply_;
};

struct NetworkFigures {
  size_t pose_frame_bytes = 0, correction_frame_bytes = 0;
  LatencySummary echo, stream;
  LatencySummary echo_with_sync;  // the echo server with a sync service registered as well
  // Process CPU time (client + server threads) per round trip, microseconds: less disturbed by
  // other work on the machine than the latencies.
  double echo_cpu_us = 0, stream_cpu_us = 0, echo_with_sync_cpu_us = 0;
  double echo_with_sync_over_echo_p50 = 0;
  double stream_over_echo_p50 = 0;  // median over rounds of stream p50 / echo p50
  struct Batch {
    size_t characters = 0;
    WireForm form = WireForm::kNested;
    int probes = 0;  // probe_count sent with the frame; 0 = the server's default
    LatencySummary rtt;
    double feet_per_s = 0;
    double server_time_us_p50 = 0;
    size_t request_bytes = 0, answer_bytes = 0;
    // The raw echo of a message of request_bytes on the same machine, right after: the
    // transport's floor for a frame this large (its answer is answer_bytes / request_bytes
    // times larger than the echo's).
    LatencySummary echo_rtt;
  };
  std::vector<Batch> batches;
  uint64_t errors = 0;
};

void ApplyBatchSettings(const Options& options, pb::PoseFrame* frame) {
  if (options.probes > 0) frame->mutable_settings()->set_probe_count(options.probes);
  if (options.algorithm == "ankle") frame->mutable_settings()->set_algorithm(pb::ALGORITHM_ANKLE);
  if (options.algorithm == "toes") frame->mutable_settings()->set_algorithm(pb::ALGORITHM_TOES);
}

NetworkFigures MeasureNetwork(const Workload& w, const Options& options) {
  NetworkFigures out;
  service::ServerOptions server_options;
  server_options.listen = "127.0.0.1:0";
  server_options.demo_level = false;
  server_options.threads = options.server_threads;
  auto started = service::Server::Start(server_options);
  if (!started.ok()) {
    std::fprintf(stderr, "server: %s\n", started.status().message().c_str());
    std::exit(2);
  }
  std::unique_ptr<service::Server> server = std::move(*started);
  if (auto info = server->levels().Commit("bench", w.mesh, {}, w.level_name); !info.ok()) {
    std::fprintf(stderr, "server: %s\n", info.status().message().c_str());
    std::exit(2);
  }
  EchoServer echo_server;
  EchoServer echo_sync_server(/*with_sync_service=*/true);
  const auto footfall_channel = MakeChannel(server->address());
  const auto echo_channel = MakeChannel(echo_server.address());
  const auto echo_sync_channel = MakeChannel(echo_sync_server.address());

  // One character, interleaved with the echo of as many bytes.
  pb::PoseFrame one;
  one.set_level_id("bench");
  FillFrame(std::span(w.pool).first(1), WireForm::kNested, &one);
  ApplyBatchSettings(options, &one);
  one.set_frame_id(1);
  one.set_time_s(1.0);
  out.pose_frame_bytes = one.ByteSizeLong();
  const EchoMessage echo_message = MakeEchoMessage(out.pose_frame_bytes);
  {
    CorrectionStream stream(footfall_channel);
    EchoStream echo(echo_channel);
    EchoStream echo_sync(echo_sync_channel);
    const int rounds = options.quick ? 2 : 10;
    const int per_round = options.quick ? 100 : 300;
    const int warmup = options.quick ? 50 : 300;
    std::vector<double> echo_us, stream_us, echo_sync_us, round_ratios, sync_ratios;
    std::vector<double> echo_cpu, stream_cpu, echo_sync_cpu;
    const auto process_cpu_s = [] {
      timespec t{};
      clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
      return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
    };
    double rtt_us = 0;
    for (int i = 0; i < warmup; ++i) {
      out.errors += !stream.RoundTrip(&one, 2, &rtt_us);
      out.errors += !echo.RoundTrip(echo_message, &rtt_us);
      out.errors += !echo_sync.RoundTrip(echo_message, &rtt_us);
    }
    out.correction_frame_bytes = stream.answer().ByteSizeLong();
    for (int round = 0; round < rounds; ++round) {
      std::vector<double> e, s;
      double cpu0 = process_cpu_s();
      for (int i = 0; i < per_round; ++i) {
        if (echo.RoundTrip(echo_message, &rtt_us))
          e.push_back(rtt_us);
        else
          ++out.errors;
      }
      double cpu1 = process_cpu_s();
      echo_cpu.push_back((cpu1 - cpu0) * 1e6 / per_round);
      for (int i = 0; i < per_round; ++i) {
        if (stream.RoundTrip(&one, 2, &rtt_us))
          s.push_back(rtt_us);
        else
          ++out.errors;
      }
      cpu0 = process_cpu_s();
      stream_cpu.push_back((cpu0 - cpu1) * 1e6 / per_round);
      std::vector<double> es;
      for (int i = 0; i < per_round; ++i) {
        if (echo_sync.RoundTrip(echo_message, &rtt_us))
          es.push_back(rtt_us);
        else
          ++out.errors;
      }
      echo_sync_cpu.push_back((process_cpu_s() - cpu0) * 1e6 / per_round);
      round_ratios.push_back(Summarize(s).p50_us / std::max(Summarize(e).p50_us, 1e-9));
      sync_ratios.push_back(Summarize(es).p50_us / std::max(Summarize(e).p50_us, 1e-9));
      echo_sync_us.insert(echo_sync_us.end(), es.begin(), es.end());
      echo_us.insert(echo_us.end(), e.begin(), e.end());
      stream_us.insert(stream_us.end(), s.begin(), s.end());
    }
    out.echo = Summarize(echo_us);
    out.stream = Summarize(stream_us);
    out.stream_over_echo_p50 = Median(round_ratios);
    out.echo_with_sync = Summarize(echo_sync_us);
    out.echo_with_sync_over_echo_p50 = Median(sync_ratios);
    out.echo_cpu_us = Median(echo_cpu);
    out.stream_cpu_us = Median(stream_cpu);
    out.echo_with_sync_cpu_us = Median(echo_sync_cpu);
    out.errors += !stream.Close().ok();
    out.errors += !echo.Close().ok();
    out.errors += !echo_sync.Close().ok();
  }

  // The batch sweep: a fresh stream per size and form. With the default settings, the large
  // packed frames are measured with one ray per foot as well (probe_count 1): the rays of the
  // default five probes alone take more than a millisecond for 1000 characters on two cores.
  struct Config {
    size_t characters;
    WireForm form;
    int probes;
  };
  std::vector<Config> configs;
  for (size_t characters : {1, 10, 100, 1000, 5000}) {
    for (WireForm form : {WireForm::kNested, WireForm::kPacked}) {
      configs.push_back({characters, form, options.probes});
    }
  }
  if (options.probes == 0) {
    for (size_t characters : {1000, 5000}) configs.push_back({characters, WireForm::kPacked, 1});
  }
  for (const Config& config : configs) {
    const size_t characters = config.characters;
    const WireForm form = config.form;
    NetworkFigures::Batch batch;
    batch.characters = characters;
    batch.form = form;
    batch.probes = config.probes;
    pb::PoseFrame frame;
    frame.set_level_id("bench");
    FillFrame(std::span(w.pool).first(characters), form, &frame);
    ApplyBatchSettings(options, &frame);
    if (config.probes > 0) frame.mutable_settings()->set_probe_count(config.probes);
    batch.request_bytes = frame.ByteSizeLong();
    const size_t feet = characters * 2;
    int iterations = characters <= 10     ? 2000
                     : characters <= 100  ? 1000
                     : characters <= 1000 ? 300
                                          : 60;
    if (options.quick) iterations = std::max(4, iterations / 20);
    const int warmup = std::max(3, iterations / 10);
    CorrectionStream stream(footfall_channel);
    std::vector<double> rtts, server_us;
    double rtt_us = 0;
    for (int i = 0; i < warmup; ++i) out.errors += !stream.RoundTrip(&frame, feet, &rtt_us);
    batch.answer_bytes = stream.answer().ByteSizeLong();
    for (int i = 0; i < iterations; ++i) {
      if (stream.RoundTrip(&frame, feet, &rtt_us)) {
        rtts.push_back(rtt_us);
        server_us.push_back(static_cast<double>(stream.answer().server_time_us()));
      } else {
        ++out.errors;
      }
    }
    out.errors += !stream.Close().ok();
    {
      EchoStream echo(echo_channel);
      const EchoMessage message = MakeEchoMessage(batch.request_bytes);
      std::vector<double> echo_rtts;
      for (int i = 0; i < warmup; ++i) out.errors += !echo.RoundTrip(message, &rtt_us);
      for (int i = 0; i < iterations; ++i) {
        if (echo.RoundTrip(message, &rtt_us)) {
          echo_rtts.push_back(rtt_us);
        } else {
          ++out.errors;
        }
      }
      out.errors += !echo.Close().ok();
      batch.echo_rtt = Summarize(echo_rtts);
    }
    double total_us = 0;
    for (double r : rtts) total_us += r;
    batch.feet_per_s =
        total_us > 0 ? static_cast<double>(feet * rtts.size()) / (total_us * 1e-6) : 0.0;
    batch.rtt = Summarize(rtts);
    batch.server_time_us_p50 = Summarize(server_us).p50_us;
    out.batches.push_back(batch);
    std::fprintf(stderr, "  batch %5zu %s%s: p50 %.0f us\n", characters,
                 std::string(WireFormName(form)).c_str(), config.probes == 1 ? ", 1 probe" : "",
                 batch.rtt.p50_us);
  }
  server->Shutdown();
  return out;
}

// ---------------------------------------------------------------------------------------------
// Observability cost: the same streams against servers that differ only in what they observe.
// off: nothing recorded; metrics: ServiceMetrics, the gRPC interceptor and a /metrics endpoint
// scraped every second; viewer: the FrameFeed and the viewer's HTTP server, nobody watching;
// viewer+browser: the same with an event-stream reader (what the page's EventSource does)
// watching the measured stream. ABAB pairs (each configuration beside off, the order
// alternating); per pair, p50 and CPU per round trip over off's; the medians of those ratios,
// with their quartiles, are the figures. The instruction counts (--observe-callgrind) are in
// tests/bench/observe_callgrind.h.

struct ObserveFigures {
  struct Config {
    std::string name;
    LatencySummary one, batch;                    // one character; kObserveBatch characters, packed
    double one_over_off = 1, batch_over_off = 1;  // medians over rounds of p50 / off's p50
    // Process CPU time (client, server and viewer threads) per round trip, microseconds, and
    // its medians over rounds against off's: less disturbed by neighbours than the latencies.
    double one_cpu_us = 0, batch_cpu_us = 0;
    double one_cpu_over_off = 1, batch_cpu_over_off = 1;
    // The spread of the pair ratios: their first and third quartiles.
    double one_q1 = 1, one_q3 = 1, batch_q1 = 1, batch_q3 = 1;
    double one_cpu_q1 = 1, one_cpu_q3 = 1, batch_cpu_q1 = 1, batch_cpu_q3 = 1;
    size_t pairs = 0;  // off/this pairs measured (0 for off)
  };
  std::vector<Config> configs;
  uint64_t scrapes = 0, viewer_events_bytes = 0;
};

constexpr size_t kObserveBatch = 1000;

// Reads an HTTP response (an event stream) from a socket and throws it away until `stop`.
class EventReader {
 public:
  EventReader(int port, const std::string& path) {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<uint16_t>(port));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (connect(fd_, reinterpret_cast<sockaddr*>(&address), sizeof(address)) != 0) return;
    const std::string request = "GET " + path + " HTTP/1.1\r\nHost: bench\r\n\r\n";
    if (send(fd_, request.data(), request.size(), MSG_NOSIGNAL) < 0) return;
    thread_ = std::thread([this] {
      char buffer[65536];
      while (!stop_.load()) {
        const ssize_t n = recv(fd_, buffer, sizeof(buffer), 0);
        if (n <= 0) break;
        bytes_.fetch_add(static_cast<uint64_t>(n));
      }
    });
  }
  ~EventReader() {
    stop_.store(true);
    shutdown(fd_, SHUT_RDWR);
    if (thread_.joinable()) thread_.join();
    close(fd_);
  }
  uint64_t bytes() const { return bytes_.load(); }

 private:
  int fd_ = -1;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> bytes_{0};
  std::thread thread_;
};

// GET `path` from 127.0.0.1:`port` over HTTP/1.0; the whole response ("" on failure).
std::string HttpGetLoopback(int port, const std::string& path) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::string response;
  if (connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0) {
    const std::string request = "GET " + path + " HTTP/1.0\r\n\r\n";
    if (send(fd, request.data(), request.size(), MSG_NOSIGNAL) > 0) {
      char buffer[65536];
      for (ssize_t n; (n = recv(fd, buffer, sizeof(buffer), 0)) > 0;) {
        response.append(buffer, static_cast<size_t>(n));
      }
    }
  }
  close(fd);
  return response;
}

// The observe section's frames: one character (nested) and kObserveBatch characters (packed).
void ObserveFrames(const Workload& w, const Options& options, pb::PoseFrame* one,
                   pb::PoseFrame* batch) {
  one->set_level_id("bench");
  FillFrame(std::span(w.pool).first(1), WireForm::kNested, one);
  ApplyBatchSettings(options, one);
  batch->set_level_id("bench");
  FillFrame(std::span(w.pool).first(kObserveBatch), WireForm::kPacked, batch);
  ApplyBatchSettings(options, batch);
}

ObserveFigures MeasureObserve(const Workload& w, const Options& options) {
  ObserveFigures out;
  struct Target {
    std::string name;
    std::unique_ptr<service::Server> server;
    std::unique_ptr<observe::MetricsEndpoint> metrics;
    std::unique_ptr<observe::ViewerServer> viewer;
    std::unique_ptr<CorrectionStream> one, batch;
    std::unique_ptr<EventReader> reader;
  };
  std::vector<Target> targets;
  for (const char* name : {"off", "metrics", "viewer", "viewer+browser"}) {
    Target t;
    t.name = name;
    service::ServerOptions server_options;
    server_options.listen = "127.0.0.1:0";
    server_options.demo_level = false;
    server_options.threads = options.server_threads;
    server_options.record_metrics = t.name == "metrics";
    server_options.frame_feed = t.name.rfind("viewer", 0) == 0;
    auto started = service::Server::Start(server_options);
    if (!started.ok() || !(*started)->levels().Commit("bench", w.mesh, {}, w.level_name).ok()) {
      std::fprintf(stderr, "observe: server did not start\n");
      std::exit(2);
    }
    t.server = std::move(*started);
    if (server_options.record_metrics) {
      auto metrics = observe::MetricsEndpoint::Start("127.0.0.1:0", t.server.get());
      if (!metrics.ok()) std::exit(2);
      t.metrics = std::move(*metrics);
    }
    if (server_options.frame_feed) {
      observe::ViewerOptions viewer_options;
      viewer_options.address = "127.0.0.1:0";
      auto viewer = observe::ViewerServer::Start(viewer_options, t.server.get());
      if (!viewer.ok()) {
        std::fprintf(stderr, "observe: %s\n", viewer.status().message().c_str());
        std::exit(2);
      }
      t.viewer = std::move(*viewer);
    }
    const auto channel = MakeChannel(t.server->address());
    t.one = std::make_unique<CorrectionStream>(channel);
    t.batch = std::make_unique<CorrectionStream>(channel);
    targets.push_back(std::move(t));
  }
  pb::PoseFrame one;
  pb::PoseFrame batch;
  ObserveFrames(w, options, &one, &batch);
  double rtt_us = 0;
  uint64_t errors = 0;
  for (Target& t : targets) {  // warm up; opens the streams (the feed sees them)
    for (int i = 0; i < 20; ++i) errors += !t.one->RoundTrip(&one, 2, &rtt_us);
    for (int i = 0; i < 3; ++i) errors += !t.batch->RoundTrip(&batch, 2 * kObserveBatch, &rtt_us);
  }
  // The browser watches both streams of its server (one reader each).
  Target& browser = targets.back();
  std::vector<std::unique_ptr<EventReader>> readers;
  for (const service::FeedStreamInfo& s : browser.server->feed()->Streams()) {
    readers.push_back(std::make_unique<EventReader>(
        browser.viewer->port(), "/api/events?stream=" + std::to_string(s.stream_id)));
  }
  // Prometheus's part: an HTTP scrape of /metrics a second.
  std::atomic<bool> stop_scraping{false};
  std::thread scraper([&] {
    while (!stop_scraping.load()) {
      out.scrapes += HttpGetLoopback(targets[1].metrics->port(), "/metrics")
                         .find("footfall_feet_solved_total") != std::string::npos;
      for (int i = 0; i < 100 && !stop_scraping.load(); ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    }
  });

  // ABAB pairs: per round, each observing configuration X is measured right beside off (off
  // then X, or X then off, alternating), a block of one-character then batch round trips each;
  // the pair's ratio is X's p50 (and CPU per round trip) over off's in the same pair. Neighbours
  // that load the machine for a while load both halves of a pair alike.
  const int rounds = options.quick ? 2 : options.observe_rounds;
  const int per_block_one = options.quick ? 50 : 200;
  const int per_block_batch = options.quick ? 4 : 20;
  std::vector<std::vector<double>> one_all(targets.size()), batch_all(targets.size());
  std::vector<std::vector<double>> one_ratio(targets.size()), batch_ratio(targets.size());
  std::vector<std::vector<double>> one_cpu(targets.size()), batch_cpu(targets.size());
  std::vector<std::vector<double>> one_cpu_ratio(targets.size()), batch_cpu_ratio(targets.size());
  const auto process_cpu_s = [] {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
  };
  struct Block {
    double one_p50 = 0, batch_p50 = 0, one_cpu_us = 0, batch_cpu_us = 0;
  };
  const auto run_block = [&](size_t i) {
    Block block;
    std::vector<double> o, b;
    const double cpu0 = process_cpu_s();
    for (int n = 0; n < per_block_one; ++n) {
      if (targets[i].one->RoundTrip(&one, 2, &rtt_us)) {
        o.push_back(rtt_us);
      } else {
        ++errors;
      }
    }
    const double cpu1 = process_cpu_s();
    block.one_cpu_us = (cpu1 - cpu0) * 1e6 / per_block_one;
    for (int n = 0; n < per_block_batch; ++n) {
      if (targets[i].batch->RoundTrip(&batch, 2 * kObserveBatch, &rtt_us)) {
        b.push_back(rtt_us);
      } else {
        ++errors;
      }
    }
    block.batch_cpu_us = (process_cpu_s() - cpu1) * 1e6 / per_block_batch;
    block.one_p50 = Summarize(o).p50_us;
    block.batch_p50 = Summarize(b).p50_us;
    one_all[i].insert(one_all[i].end(), o.begin(), o.end());
    batch_all[i].insert(batch_all[i].end(), b.begin(), b.end());
    one_cpu[i].push_back(block.one_cpu_us);
    batch_cpu[i].push_back(block.batch_cpu_us);
    return block;
  };
  for (int round = 0; round < rounds; ++round) {
    for (size_t x = 1; x < targets.size(); ++x) {
      Block off;
      Block on;
      if ((round + x) % 2 == 0) {
        off = run_block(0);
        on = run_block(x);
      } else {
        on = run_block(x);
        off = run_block(0);
      }
      one_ratio[x].push_back(on.one_p50 / std::max(off.one_p50, 1e-9));
      batch_ratio[x].push_back(on.batch_p50 / std::max(off.batch_p50, 1e-9));
      one_cpu_ratio[x].push_back(on.one_cpu_us / std::max(off.one_cpu_us, 1e-9));
      batch_cpu_ratio[x].push_back(on.batch_cpu_us / std::max(off.batch_cpu_us, 1e-9));
    }
  }
  stop_scraping.store(true);
  scraper.join();
  for (const auto& r : readers) out.viewer_events_bytes += r->bytes();
  readers.clear();
  const auto spread = [](const std::vector<double>& ratios) {
    std::vector<double> sorted = ratios;
    std::sort(sorted.begin(), sorted.end());
    return std::pair(Percentile(sorted, 0.25), Percentile(sorted, 0.75));
  };
  for (size_t i = 0; i < targets.size(); ++i) {
    ObserveFigures::Config c;
    c.name = targets[i].name;
    c.one = Summarize(one_all[i]);
    c.batch = Summarize(batch_all[i]);
    c.pairs = one_ratio[i].size();
    if (i > 0) {
      c.one_over_off = Median(one_ratio[i]);
      c.batch_over_off = Median(batch_ratio[i]);
      c.one_cpu_over_off = Median(one_cpu_ratio[i]);
      c.batch_cpu_over_off = Median(batch_cpu_ratio[i]);
      std::tie(c.one_q1, c.one_q3) = spread(one_ratio[i]);
      std::tie(c.batch_q1, c.batch_q3) = spread(batch_ratio[i]);
      std::tie(c.one_cpu_q1, c.one_cpu_q3) = spread(one_cpu_ratio[i]);
      std::tie(c.batch_cpu_q1, c.batch_cpu_q3) = spread(batch_cpu_ratio[i]);
    }
    c.one_cpu_us = Median(one_cpu[i]);
    c.batch_cpu_us = Median(batch_cpu[i]);
    std::fprintf(stderr,
                 "  %-15s one p50 %.0f us (x%.3f [%.3f, %.3f]) cpu %.0f us (x%.3f [%.3f, %.3f]); "
                 "%zu packed p50 %.0f us (x%.3f [%.3f, %.3f]) cpu %.0f us (x%.3f [%.3f, %.3f]), "
                 "%zu pairs\n",
                 c.name.c_str(), c.one.p50_us, c.one_over_off, c.one_q1, c.one_q3, c.one_cpu_us,
                 c.one_cpu_over_off, c.one_cpu_q1, c.one_cpu_q3, kObserveBatch, c.batch.p50_us,
                 c.batch_over_off, c.batch_q1, c.batch_q3, c.batch_cpu_us, c.batch_cpu_over_off,
                 c.batch_cpu_q1, c.batch_cpu_q3, c.pairs);
    out.configs.push_back(c);
  }
  for (Target& t : targets) {
    errors += !t.one->Close().ok();
    errors += !t.batch->Close().ok();
    t.viewer.reset();
    t.metrics.reset();
    t.server->Shutdown();
  }
  if (errors > 0) std::fprintf(stderr, "observe: %llu errors\n", (unsigned long long)errors);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Observability cost in instructions (--observe-callgrind): footfall-server under callgrind with
// instrumentation off until the measured frames, then the instructions the whole server process
// executes (gRPC, decode, solve, encode, recording, the viewer's threads) per round trip, for the
// same frames with each configuration. Instruction counts barely move with the machine's load,
// unlike times.

struct CallgrindFigures {
  struct Config {
    std::string name;
    double one_ir = 0, batch_ir = 0;  // server instructions per round trip
    double one_over_off = 0, batch_over_off = 0;
    // The application part (ApplicationInstructions), per round trip and over off's.
    double one_app_ir = 0, batch_app_ir = 0;
    double one_app_over_off = 0, batch_app_over_off = 0;
  };
  std::vector<Config> configs;
  int one_frames = 0, batch_frames = 0;
  std::string note;  // why nothing was measured
};

// footfall-server under valgrind, started with `flags`; its gRPC and viewer addresses from its
// stdout.
class CallgrindServer {
 public:
  CallgrindServer(const std::filesystem::path& server, const std::filesystem::path& out_dir,
                  const std::vector<std::string>& flags) {
    int out[2];
    if (pipe(out) != 0) return;
    pid_ = fork();
    if (pid_ == 0) {
      dup2(out[1], STDOUT_FILENO);
      close(out[0]);
      std::vector<std::string> args = {"valgrind",
                                       "--tool=callgrind",
                                       "--instr-atstart=no",
                                       "--callgrind-out-file=" + (out_dir / "cg.%p").string(),
                                       "--log-file=" + (out_dir / "valgrind.%p.log").string(),
                                       server.string()};
      args.insert(args.end(), flags.begin(), flags.end());
      std::vector<char*> argv;
      for (std::string& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execvp("valgrind", argv.data());
      _exit(127);
    }
    close(out[1]);
    FILE* lines = fdopen(out[0], "r");
    char line[512];
    const bool viewer = std::find(flags.begin(), flags.end(), "--viewer") != flags.end();
    while (std::fgets(line, sizeof(line), lines) != nullptr) {
      const std::string text(line);
      if (text.rfind("footfall-server listening on ", 0) == 0) {
        address_ = text.substr(29, text.find_first_of("\r\n") - 29);
      } else if (text.rfind("viewer on http://", 0) == 0) {
        viewer_port_ = std::atoi(text.substr(text.rfind(':') + 1).c_str());
      }
      if (!address_.empty() && (!viewer || viewer_port_ > 0)) break;
    }
    lines_ = lines;  // kept open: the server writes more, and a closed pipe would kill it
  }
  ~CallgrindServer() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      waitpid(pid_, nullptr, 0);
    }
    if (lines_ != nullptr) std::fclose(lines_);
  }
  bool ok() const { return pid_ > 0 && !address_.empty(); }
  const std::string& address() const { return address_; }
  int viewer_port() const { return viewer_port_; }
  // callgrind_control `command` ("-i on", "-z", "-d") on the server; true when it ran.
  bool Control(const std::string& command) const {
    return std::system(
               fmt::format("callgrind_control {} {} >/dev/null 2>&1", command, pid_).c_str()) == 0;
  }
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  FILE* lines_ = nullptr;
  std::string address_;
  int viewer_port_ = 0;
};

// Instructions of a dump outside gRPC core (libgrpc, libgpr), Abseil and the dynamic loader's
// TLS lookups (callgrind_annotate's per-function self counts, summed): under valgrind, which runs
// one thread at a time, those are dominated by work that follows the wall clock (pollers, timers,
// spinning on a lock whose holder cannot run), not the frames. The application path (footfall,
// protobuf, Embree, gRPC's C++ layer where interceptors run, libc, libstdc++) stays.
double ApplicationInstructions(const std::filesystem::path& dump) {
  FILE* annotate = popen(
      fmt::format("callgrind_annotate --threshold=100 --auto=no '{}' 2>/dev/null", dump.string())
          .c_str(),
      "r");
  if (annotate == nullptr) return 0;
  double total = 0;
  char buffer[4096];
  while (std::fgets(buffer, sizeof(buffer), annotate) != nullptr) {
    std::string line(buffer);
    while (!line.empty() && (line.back() == '\n' || line.back() == ' ')) line.pop_back();
    const size_t digits = line.find_first_not_of(' ');
    if (line.empty() || line.back() != ']' || digits == std::string::npos ||
        !std::isdigit(static_cast<unsigned char>(line[digits]))) {
      continue;
    }
    std::string count = line.substr(digits, line.find(' ', digits) - digits);
    std::erase(count, ',');
    const std::string object = line.substr(line.rfind('/') + 1);
    const bool grpc_core = object.rfind("libgrpc", 0) == 0 && object.rfind("libgrpc++", 0) != 0;
    const bool background = grpc_core || object.rfind("libgpr", 0) == 0 ||
                            object.rfind("libabsl_", 0) == 0 || object.rfind("ld-linux", 0) == 0;
    if (!background) total += std::atof(count.c_str());
  }
  pclose(annotate);
  return total;
}

// The "totals:" (or "summary:") instruction count of the newest dump in `dir` of `pid`, and its
// application part in `application`; 0 when none. Removes the dumps, keeping the newest as
// `keep_as` when that is not empty.
double LatestDumpInstructions(const std::filesystem::path& dir, pid_t pid,
                              const std::filesystem::path& keep_as, double* application) {
  const std::string prefix = fmt::format("cg.{}", pid);
  std::filesystem::path newest;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) == 0 && (newest.empty() || name > newest.filename().string())) {
      newest = entry.path();
    }
  }
  double total = 0;
  std::ifstream in(newest);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("totals: ", 0) == 0 || line.rfind("summary: ", 0) == 0) {
      total = std::atof(line.c_str() + line.find(' ') + 1);
    }
  }
  in.close();
  *application = newest.empty() ? 0 : ApplicationInstructions(newest);
  if (!keep_as.empty() && !newest.empty()) std::filesystem::copy_file(newest, keep_as);
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().filename().string().rfind(prefix, 0) == 0) std::filesystem::remove(entry);
  }
  return total;
}

// Server instructions per round trip of `frame` on `stream` over `count` round trips (after the
// warm-up the caller did); 0 on failure.
double InstructionsPerRoundTrip(const CallgrindServer& server, const std::filesystem::path& dir,
                                const std::filesystem::path& keep_as, CorrectionStream* stream,
                                pb::PoseFrame* frame, size_t feet, int count, double* application) {
  double rtt_us = 0;
  if (!server.Control("-z")) return 0;
  for (int i = 0; i < count; ++i) {
    if (!stream->RoundTrip(frame, feet, &rtt_us)) return 0;
  }
  if (!server.Control("-d")) return 0;
  const double total = LatestDumpInstructions(dir, server.pid(), keep_as, application);
  *application /= count;
  return total / count;
}

CallgrindFigures MeasureObserveInstructions(const Options& options, pb::PoseFrame* one,
                                            pb::PoseFrame* batch) {
  CallgrindFigures out;
  out.one_frames = options.quick ? 20 : 200;
  out.batch_frames = options.quick ? 2 : 20;
  const std::filesystem::path bin = std::filesystem::read_symlink("/proc/self/exe").parent_path();
  const std::filesystem::path server_path = options.observe_server.empty()
                                                ? bin / "footfall-server"
                                                : std::filesystem::path(options.observe_server);
  std::filesystem::path level = options.level_path;
  if (level.empty()) level = std::filesystem::path(FOOTFALL_DATA_DIR) / "levels" / "nav_test.obj";
  if (!std::filesystem::exists(server_path) || !std::filesystem::exists(level) ||
      std::system("valgrind --version >/dev/null 2>&1") != 0) {
    out.note = "needs valgrind, footfall-server beside footfall-bench and the level file";
    return out;
  }
  level = std::filesystem::absolute(level);
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / fmt::format("footfall-bench-cg-{}", getpid());
  std::filesystem::create_directories(dir);
  one->set_level_id("bench");
  batch->set_level_id("bench");
  for (const char* name : {"off", "metrics", "viewer", "viewer+browser"}) {
    const std::string config = name;
    std::vector<std::string> flags = {"--listen",
                                      "127.0.0.1:0",
                                      "--no-demo",
                                      "--threads",
                                      "1",
                                      "--asset-root",
                                      level.parent_path().string(),
                                      "--level",
                                      "bench=" + level.filename().string(),
                                      "--log-level",
                                      "warn"};
    if (config == "metrics") flags.insert(flags.end(), {"--metrics", "127.0.0.1:0"});
    if (config.rfind("viewer", 0) == 0) flags.insert(flags.end(), {"--viewer", "127.0.0.1:0"});
    CallgrindServer server(server_path, dir, flags);
    if (!server.ok()) {
      out.note = "footfall-server did not start under valgrind";
      break;
    }
    const auto channel = MakeChannel(server.address());
    CorrectionStream one_stream(channel);
    CorrectionStream batch_stream(channel);
    double rtt_us = 0;
    bool warm = true;
    for (int i = 0; i < 5; ++i) warm = warm && one_stream.RoundTrip(one, 2, &rtt_us);
    for (int i = 0; i < 2; ++i)
      warm = warm && batch_stream.RoundTrip(batch, 2 * kObserveBatch, &rtt_us);
    std::vector<std::unique_ptr<EventReader>> readers;
    if (config == "viewer+browser") {  // watches both streams (ids 1 and 2 in a fresh server)
      for (int id : {1, 2}) {
        readers.push_back(std::make_unique<EventReader>(
            server.viewer_port(), "/api/events?stream=" + std::to_string(id)));
      }
      std::this_thread::sleep_for(std::chrono::seconds(2));  // both watching
    }
    CallgrindFigures::Config c;
    c.name = config;
    if (warm && server.Control("-i on")) {
      const auto keep = [&](const char* what) {
        if (options.observe_callgrind_dir.empty()) return std::filesystem::path();
        std::string file = config + "-" + what + ".callgrind";
        std::replace(file.begin(), file.end(), '+', '-');
        return std::filesystem::path(options.observe_callgrind_dir) / file;
      };
      c.one_ir = InstructionsPerRoundTrip(server, dir, keep("one"), &one_stream, one, 2,
                                          out.one_frames, &c.one_app_ir);
      c.batch_ir = InstructionsPerRoundTrip(server, dir, keep("batch"), &batch_stream, batch,
                                            2 * kObserveBatch, out.batch_frames, &c.batch_app_ir);
      server.Control("-i off");
    }
    readers.clear();
    (void)one_stream.Close();
    (void)batch_stream.Close();
    if (c.one_ir == 0 || c.batch_ir == 0) out.note = "a callgrind measurement failed";
    const double off_one = out.configs.empty() ? c.one_ir : out.configs.front().one_ir;
    const double off_batch = out.configs.empty() ? c.batch_ir : out.configs.front().batch_ir;
    c.one_over_off = c.one_ir / std::max(off_one, 1.0);
    c.batch_over_off = c.batch_ir / std::max(off_batch, 1.0);
    const CallgrindFigures::Config& off = out.configs.empty() ? c : out.configs.front();
    c.one_app_over_off = c.one_app_ir / std::max(off.one_app_ir, 1.0);
    c.batch_app_over_off = c.batch_app_ir / std::max(off.batch_app_ir, 1.0);
    std::fprintf(
        stderr,
        "  callgrind %-15s one %.0f Ir/frame (x%.4f), application %.0f (x%.4f); %zu packed "
        "%.0f Ir/frame (x%.4f), application %.0f (x%.4f)\n",
        c.name.c_str(), c.one_ir, c.one_over_off, c.one_app_ir, c.one_app_over_off, kObserveBatch,
        c.batch_ir, c.batch_over_off, c.batch_app_ir, c.batch_app_over_off);
    out.configs.push_back(c);
  }
  std::filesystem::remove_all(dir);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Codec: every (de)serialization step of one round trip, in-process, per foot.

struct CodecFigures {
  WireForm form = WireForm::kNested;
  size_t characters = 0;
  // Nanoseconds per foot, medians of repeated passes.
  double client_serialize_ns = 0;     // PoseFrame -> bytes
  double server_parse_ns = 0;         // bytes -> reused heap PoseFrame (Clear frees submessages)
  double server_parse_arena_ns = 0;   // bytes -> PoseFrame on an arena reset per frame (the
                                      // stream reactor's FrameSlot)
  double server_decode_ns = 0;        // PoseFrame -> core (DecodeFrame, validation)
  double server_encode_ns = 0;        // core -> reused CorrectionFrame (EncodeCorrections)
  double server_encode_clear_ns = 0;  // the same after CorrectionFrame::Clear()
  double server_serialize_ns = 0;     // CorrectionFrame -> bytes
  double client_parse_ns = 0;         // bytes -> reused CorrectionFrame
};

CodecFigures MeasureCodec(const Workload& w, const Options& options, WireForm form,
                          size_t characters) {
  CodecFigures out;
  out.form = form;
  out.characters = characters;
  pb::PoseFrame request, server_request;
  request.set_level_id("bench");
  request.set_frame_id(1);
  FillFrame(std::span(w.pool).first(characters), form, &request);
  service::DecodedFrame decoded;
  const core::SolverSettings defaults;
  const service::Limits limits;
  pb::CorrectionFrame answer, client_answer;
  std::string request_bytes, answer_bytes;
  const double feet = static_cast<double>(characters * 2);
  std::vector<double> cs, sp, spa, sd, se, sec, ss, cp;
  std::vector<char> block(16 << 10);
  google::protobuf::ArenaOptions arena_options;
  arena_options.initial_block = block.data();
  arena_options.initial_block_size = block.size();
  arena_options.max_block_size = size_t{1} << 20;
  google::protobuf::Arena arena(arena_options);
  const int passes = options.quick ? 3 : 9;
  for (int pass = 0; pass < passes + 1; ++pass) {
    const double t_cs = CpuSeconds([&] { request.SerializeToString(&request_bytes); });
    const double t_sp = CpuSeconds([&] { server_request.ParseFromString(request_bytes); });
    const double t_spa = CpuSeconds([&] {
      arena.Reset();
      google::protobuf::Arena::CreateMessage<pb::PoseFrame>(&arena)->ParseFromString(request_bytes);
    });
    const double t_sd =
        CpuSeconds([&] { (void)service::DecodeFrame(server_request, defaults, limits, &decoded); });
    service::SolveCharacters(*w.level, {}, 0, decoded.characters.size(), &decoded);
    const double t_sec = CpuSeconds([&] {
      answer.Clear();
      service::EncodeCorrections(decoded, &answer);
    });
    const double t_se = CpuSeconds([&] { service::EncodeCorrections(decoded, &answer); });
    const double t_ss = CpuSeconds([&] { answer.SerializeToString(&answer_bytes); });
    const double t_cp = CpuSeconds([&] { client_answer.ParseFromString(answer_bytes); });
    if (pass == 0) continue;  // warm-up: buffers sized
    cs.push_back(t_cs * 1e9 / feet);
    sp.push_back(t_sp * 1e9 / feet);
    spa.push_back(t_spa * 1e9 / feet);
    sd.push_back(t_sd * 1e9 / feet);
    se.push_back(t_se * 1e9 / feet);
    sec.push_back(t_sec * 1e9 / feet);
    ss.push_back(t_ss * 1e9 / feet);
    cp.push_back(t_cp * 1e9 / feet);
  }
  out.client_serialize_ns = Median(cs);
  out.server_parse_ns = Median(sp);
  out.server_parse_arena_ns = Median(spa);
  out.server_decode_ns = Median(sd);
  out.server_encode_ns = Median(se);
  out.server_encode_clear_ns = Median(sec);
  out.server_serialize_ns = Median(ss);
  out.client_parse_ns = Median(cp);
  return out;
}

// ---------------------------------------------------------------------------------------------
// The server's frame split: one decoded 1000-character frame solved inline (one thread) and
// through FrameSolver on a WorkerPool of all cores, wall-clock; what a large frame gets from
// the second core on this (shared) machine.

struct PoolFigures {
  uint32_t probes = 0;
  double inline_us = 0, pool_us = 0;
};

PoolFigures MeasurePool(const Workload& w, const Options& options, uint32_t probes) {
  PoolFigures out;
  out.probes = probes;
  pb::PoseFrame request;
  request.set_level_id("bench");
  FillFrame(std::span(w.pool).first(1000), WireForm::kPacked, &request);
  service::DecodedFrame decoded;
  core::SolverSettings settings;
  settings.probe_count = probes;
  if (!service::DecodeFrame(request, settings, service::Limits(), &decoded).ok()) std::exit(2);
  service::WorkerPool pool(std::max(1u, std::thread::hardware_concurrency()));
  service::FrameSolver inline_solver;
  service::FrameSolver pool_solver;
  pool_solver.pool = &pool;
  std::vector<double> inline_us, pool_us;
  const int passes = options.quick ? 5 : 41;
  for (int pass = 0; pass < passes; ++pass) {
    inline_us.push_back(1e6 *
                        TimeSeconds([&] { inline_solver.Solve(*w.level, {}, &decoded, [] {}); }));
    std::mutex mutex;
    std::condition_variable cv;
    bool done = false;
    pool_us.push_back(1e6 * TimeSeconds([&] {
                        pool_solver.Solve(*w.level, {}, &decoded, [&] {
                          std::lock_guard lock(mutex);
                          done = true;
                          cv.notify_one();
                        });
                        std::unique_lock lock(mutex);
                        cv.wait(lock, [&] { return done; });
                      }));
  }
  out.inline_us = Median(inline_us);
  out.pool_us = Median(pool_us);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Level build.

struct BuildFigures {
  size_t triangles = 0;
  double build_ms = 0;
  double resident_bytes_per_triangle = 0;  // RSS delta: the level alone, mesh freed
  double embree_bytes_per_triangle = 0;    // LevelInfo::memory_bytes (Embree's own count)
};

BuildFigures MeasureBuild(const level::EmbreeDevice& device, size_t min_triangles, int passes) {
  BuildFigures out;
  std::vector<double> times_ms, resident, counted;
  for (int pass = 0; pass < passes; ++pass) {
    TrimHeap();
    const uint64_t rss_before = ResidentBytes();
    std::shared_ptr<const level::Level> level;
    {
      level::MeshData mesh = MakeTerrain(min_triangles);
      const std::vector<uint8_t> layers(mesh.triangle_count(), 0);
      out.triangles = mesh.triangle_count();
      const double seconds = TimeSeconds([&] {
        auto built = level::Level::Build(device, mesh, layers, "terrain", 1, "terrain");
        if (!built.ok()) {
          std::fprintf(stderr, "%s\n", built.status().message().c_str());
          std::exit(2);
        }
        level = *built;
      });
      times_ms.push_back(seconds * 1e3);
    }
    TrimHeap();
    const double triangles = static_cast<double>(out.triangles);
    resident.push_back(static_cast<double>(ResidentBytes() - rss_before) / triangles);
    counted.push_back(static_cast<double>(level->info().memory_bytes) / triangles);
  }
  out.build_ms = Median(times_ms);
  out.resident_bytes_per_triangle = Median(resident);
  out.embree_bytes_per_triangle = Median(counted);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Report.

Json Rtt(const LatencySummary& s) {
  return {{"p50", s.p50_us}, {"p90", s.p90_us}, {"p99", s.p99_us}, {"max", s.max_us}};
}

std::string Rate(double per_s) {
  if (per_s >= 1e6) return fmt::format("{:.2f}M", per_s / 1e6);
  if (per_s >= 1e3) return fmt::format("{:.1f}k", per_s / 1e3);
  return fmt::format("{:.0f}", per_s);
}

std::string Verdict(bool met) { return met ? "met" : "MISSED"; }

int Run(const Options& options) {
  const MachineInfo machine = ReadMachineInfo();
  std::fprintf(stderr, "footfall-bench%s: %s, %u cores, load %s\n", options.quick ? " --quick" : "",
               machine.cpu_model.c_str(), machine.cores, machine.load_average.c_str());
  Workload w;
  LoadWorkload(options, &w);
  std::fprintf(stderr, "level %s: %zu triangles, %zu characters\n", w.level_name.c_str(),
               w.mesh.triangle_count(), w.pool.size());

  RayFigures rays;
  if (options.Runs("rays")) {
    std::fprintf(stderr, "rays ...\n");
    rays = MeasureRays(w, options);
  }
  std::vector<SolverFigures> solver;
  const core::SolverSettings defaults;
  SolverFigures stateful;
  if (options.Runs("solver")) {
    std::fprintf(stderr, "solver ...\n");
    for (core::Algorithm algorithm : {core::Algorithm::kAnkle, core::Algorithm::kToes}) {
      for (uint32_t probes : {1u, 3u, 5u}) {
        solver.push_back(MeasureSolver(w, options, algorithm, probes, /*stateful=*/false));
      }
    }
    stateful =
        MeasureSolver(w, options, defaults.algorithm, defaults.probe_count, /*stateful=*/true);
  }
  std::vector<CodecFigures> codec;
  if (options.Runs("codec")) {
    std::fprintf(stderr, "codec ...\n");
    for (WireForm form : {WireForm::kNested, WireForm::kPacked}) {
      codec.push_back(MeasureCodec(w, options, form, 1000));
    }
  }
  std::vector<PoolFigures> pool;
  if (options.Runs("codec")) {
    for (uint32_t probes : {1u, 5u}) pool.push_back(MeasurePool(w, options, probes));
  }
  NetworkFigures network;
  if (options.Runs("network")) {
    std::fprintf(stderr, "network ...\n");
    network = MeasureNetwork(w, options);
  }
  std::vector<BuildFigures> builds;
  ObserveFigures observe_figures;
  if (options.Runs("observe")) {
    std::fprintf(stderr, "observe (metrics and viewer cost) ...\n");
    observe_figures = MeasureObserve(w, options);
  }
  CallgrindFigures observe_instructions;
  if (options.Runs("observe") && options.observe_callgrind) {
    std::fprintf(stderr, "observe under callgrind (instructions per frame) ...\n");
    pb::PoseFrame one;
    pb::PoseFrame batch;
    ObserveFrames(w, options, &one, &batch);
    observe_instructions = MeasureObserveInstructions(options, &one, &batch);
    if (!observe_instructions.note.empty()) {
      std::fprintf(stderr, "  callgrind: %s\n", observe_instructions.note.c_str());
    }
  }
  if (options.Runs("build")) {
    std::fprintf(stderr, "level build ...\n");
    level::EmbreeDevice device;
    MeasureBuild(device, 10'000, 1);  // starts Embree's threads: not counted
    std::vector<size_t> sizes = {10'000, 100'000, 1'000'000, 4'000'000};
    if (options.quick) sizes = {10'000, 100'000};
    for (size_t size : sizes) {
      builds.push_back(MeasureBuild(device, size, size >= 4'000'000 ? 1 : 3));
    }
  }

  MovingFigures moving;
  if (options.Runs("moving")) {
    std::fprintf(stderr, "moving ground ...\n");
    moving = MeasureMoving(options.quick);
  }

  // ---- table
  const SolverFigures* toes1 = nullptr;
  for (const SolverFigures& s : solver) {
    if (s.algorithm == "toes" && s.probes == 1) toes1 = &s;
  }
  double min_solver_ratio = solver.empty() ? 0.0 : 1e9;
  for (const SolverFigures& s : solver)
    min_solver_ratio = std::min(min_solver_ratio, s.solver_over_embree);
  double min_solver_ratio_level_flags = solver.empty() ? 0.0 : 1e9;
  for (const SolverFigures& s : solver) {
    min_solver_ratio_level_flags =
        std::min(min_solver_ratio_level_flags, s.solver_over_embree_level_flags);
  }
  // Per settings: [0] the frames' own (options.probes), [1] the extra one-ray rows.
  const NetworkFigures::Batch* thousand[2] = {nullptr, nullptr};
  double best_e2e_feet_per_s[2] = {0, 0};
  for (const NetworkFigures::Batch& b : network.batches) {
    const int k = b.probes == options.probes ? 0 : 1;
    if (b.characters == 1000 &&
        (thousand[k] == nullptr || b.rtt.p50_us < thousand[k]->rtt.p50_us)) {
      thousand[k] = &b;
    }
    best_e2e_feet_per_s[k] = std::max(best_e2e_feet_per_s[k], b.feet_per_s);
  }
  const std::string settings_name = options.probes > 0
                                        ? fmt::format("{} probe(s)", options.probes)
                                        : fmt::format("defaults, {} probes", defaults.probe_count);
  const BuildFigures* million = nullptr;
  for (const BuildFigures& b : builds) {
    if (b.triangles >= 1'000'000 && b.triangles < 2'000'000) million = &b;
  }

  fmt::print("\nfootfall-bench on {} ({} cores), gRPC {}, Embree {}, protobuf {}\n",
             machine.cpu_model, machine.cores, machine.grpc_version, machine.embree_version,
             machine.protobuf_version);
  fmt::print("level {}: {} triangles; load average at start {}\n\n", w.level_name,
             w.mesh.triangle_count(), machine.load_average);
  fmt::print("round trips (us)               p50      p90      p99      max\n");
  fmt::print("  echo ({:4} B)          {:8.1f} {:8.1f} {:8.1f} {:8.1f}\n", network.pose_frame_bytes,
             network.echo.p50_us, network.echo.p90_us, network.echo.p99_us, network.echo.max_us);
  fmt::print("  stream, 1 character    {:8.1f} {:8.1f} {:8.1f} {:8.1f}   stream/echo p50 {:.2f}x\n",
             network.stream.p50_us, network.stream.p90_us, network.stream.p99_us,
             network.stream.max_us, network.stream_over_echo_p50);
  fmt::print("  echo + a sync service  {:8.1f} {:8.1f} {:8.1f} {:8.1f}   its/echo p50 {:.2f}x\n",
             network.echo_with_sync.p50_us, network.echo_with_sync.p90_us,
             network.echo_with_sync.p99_us, network.echo_with_sync.max_us,
             network.echo_with_sync_over_echo_p50);
  fmt::print(
      "  CPU per round trip (client + server, us): echo {:.1f}, stream {:.1f}, echo + sync "
      "service {:.1f}\n",
      network.echo_cpu_us, network.stream_cpu_us, network.echo_with_sync_cpu_us);
  fmt::print(
      "\nbatch (one stream, ping-pong)  p50      p90      p99      max   feet/s  server p50  "
      "echo p50 (request's bytes)  req/ans bytes\n");
  for (const NetworkFigures::Batch& b : network.batches) {
    const std::string form = b.probes == options.probes
                                 ? std::string(WireFormName(b.form))
                                 : fmt::format("{}, {} probe", WireFormName(b.form), b.probes);
    fmt::print("  {:5} {:15} {:8.0f} {:8.0f} {:8.0f} {:8.0f} {:>8} {:9.0f} {:26.0f}  {}/{}\n",
               b.characters, form, b.rtt.p50_us, b.rtt.p90_us, b.rtt.p99_us, b.rtt.max_us,
               Rate(b.feet_per_s), b.server_time_us_p50, b.echo_rtt.p50_us, b.request_bytes,
               b.answer_bytes);
  }
  if (moving.characters > 0) {
    fmt::print(
        "\nmoving ground (one frame, thread CPU time, medians): {} characters on {} parts, "
        "{} moving\n",
        moving.characters, moving.parts, moving.parts);
    fmt::print("  static ground frame {:9.0f} us\n", moving.static_frame_us);
    fmt::print(
        "  moving ground frame {:9.0f} us  (of which {:.0f} us: {} transforms + top-level "
        "commit)   moving/static {:.2f}x (target <= 1.3)\n",
        moving.moving_frame_us, moving.recommit_us, moving.parts, moving.moving_over_static);
    fmt::print(
        "  level of 1,000 parts: {} bytes ({} bytes with the same triangles static); one "
        "stream's top level of them: {} bytes\n",
        moving.parts_level_bytes, moving.static_level_bytes, moving.posed_top_level_bytes);
  }
  fmt::print(
      "\nsolver (in-process, CPU time)   feet/s  rays/foot  solver rays/s  raw Embree rays/s  "
      "solver/embree  (Level's flags: raw rays/s, ratio)\n");
  std::vector<const SolverFigures*> rows;
  for (const SolverFigures& s : solver) rows.push_back(&s);
  if (!solver.empty()) rows.push_back(&stateful);
  for (const SolverFigures* s : rows) {
    fmt::print("  {:5} {} probe(s){:10} {:>8} {:9.2f} {:>14} {:>18} {:12.2f}x  ({:>8}, {:.2f}x)\n",
               s->algorithm, s->probes, s->stateful ? ", stream" : "", Rate(s->feet_per_s),
               s->rays_per_foot, Rate(s->solver_rays_per_s), Rate(s->raw_rays_per_s),
               s->solver_over_embree, Rate(s->raw_level_flags_rays_per_s),
               s->solver_over_embree_level_flags);
  }
  if (!codec.empty()) {
    fmt::print(
        "\ncodec, ns per foot ({} characters)  client ser  server parse (arena)  decode  "
        "encode (after Clear)  server ser  client parse  total\n",
        codec.front().characters);
    for (const CodecFigures& c : codec) {
      const double total = c.client_serialize_ns + c.server_parse_arena_ns + c.server_decode_ns +
                           c.server_encode_ns + c.server_serialize_ns + c.client_parse_ns;
      fmt::print(
          "  {:6}                          {:10.1f} {:12.1f} ({:6.1f}) {:7.1f} {:7.1f} "
          "({:6.1f}) {:11.1f} {:13.1f} {:6.1f}\n",
          WireFormName(c.form), c.client_serialize_ns, c.server_parse_ns, c.server_parse_arena_ns,
          c.server_decode_ns, c.server_encode_ns, c.server_encode_clear_ns, c.server_serialize_ns,
          c.client_parse_ns, total);
    }
  }
  for (const PoolFigures& p : pool) {
    fmt::print(
        "  1000 characters, {} probe(s): solved inline {:.0f} us, on the worker pool {:.0f} "
        "us ({:.2f}x)\n",
        p.probes, p.inline_us, p.pool_us, p.inline_us / std::max(p.pool_us, 1e-9));
  }
  fmt::print("\nrays ({} foot rays, same mesh)  rays/s\n", rays.rays);
  fmt::print("  Embree rtcIntersect1         {:>8}   {:.1f}x Bullet\n",
             Rate(rays.embree1_rays_per_s), rays.embree1_over_bullet);
  fmt::print("  Embree rtcIntersect8 packets {:>8}   {:.1f}x Bullet\n",
             Rate(rays.embree8_rays_per_s), rays.embree8_over_bullet);
  fmt::print("  rtcIntersect8, Level's flags  {:>8}   (robust scene)\n",
             Rate(rays.embree8_level_flags_rays_per_s));
  fmt::print("  footfall Level::CastRays(64) {:>8}\n", Rate(rays.level_rays_per_s));
  fmt::print("  Bullet rayTest               {:>8}   (hits: Embree {}, Bullet {})\n",
             Rate(rays.bullet_rays_per_s), rays.embree_hits, rays.bullet_hits);
  fmt::print("\nlevel build     triangles  build ms  resident B/tri  Embree-counted B/tri\n");
  for (const BuildFigures& b : builds) {
    fmt::print("  {:>20} {:9.1f} {:15.1f} {:21.1f}\n", b.triangles, b.build_ms,
               b.resident_bytes_per_triangle, b.embree_bytes_per_triangle);
  }
  fmt::print("\ntargets\n");
  fmt::print("  stream p50 <= 1.2x echo p50: {:.2f}x  {}\n", network.stream_over_echo_p50,
             Verdict(network.stream_over_echo_p50 <= 1.2));
  for (int k = 0; k < 2; ++k) {
    if (thousand[k] == nullptr) continue;
    fmt::print("  1000 characters p50 < 1 ms: {:.0f} us ({}, {})  {}\n", thousand[k]->rtt.p50_us,
               WireFormName(thousand[k]->form), k == 0 ? settings_name : "1 probe",
               Verdict(thousand[k]->rtt.p50_us < 1000));
  }
  fmt::print("  solver >= 0.5x raw Embree per ray: worst {:.2f}x  {}\n", min_solver_ratio,
             Verdict(min_solver_ratio >= 0.5));
  fmt::print("    against raw Embree with the Level's (robust) scene flags: worst {:.2f}x  {}\n",
             min_solver_ratio_level_flags, Verdict(min_solver_ratio_level_flags >= 0.5));
  if (toes1 != nullptr) {
    fmt::print("  toes 1 probe > 2M feet/s: {}  {}\n", Rate(toes1->feet_per_s),
               Verdict(toes1->feet_per_s > 2e6));
  }
  for (int k = 0; k < 2; ++k) {
    if (k == 1 && best_e2e_feet_per_s[1] == 0) continue;
    fmt::print("  end to end > 1M feet/s: {} ({})  {}\n", Rate(best_e2e_feet_per_s[k]),
               k == 0 ? settings_name : "1 probe", Verdict(best_e2e_feet_per_s[k] > 1e6));
  }
  if (million != nullptr) {
    fmt::print("  1M triangles < 1 s, < 120 B/tri: {:.0f} ms, {:.1f} B/tri  {}\n",
               million->build_ms, million->resident_bytes_per_triangle,
               Verdict(million->build_ms < 1000 && million->resident_bytes_per_triangle < 120));
  }
  fmt::print("  Embree >= 3x Bullet per ray: {:.1f}x  {}\n", rays.embree1_over_bullet,
             Verdict(rays.embree1_over_bullet >= 3));
  for (const ObserveFigures::Config& c : observe_figures.configs) {
    if (c.name == "off") continue;
    const double limit = c.name == "metrics" ? 1.02 : c.name == "viewer" ? 1.02 : 1.05;
    fmt::print(
        "  {} p50 <= {:.2f}x off ({} ABAB pairs, median [quartiles]): one character {:.3f}x "
        "[{:.3f}, {:.3f}] (CPU {:.3f}x), {} characters {:.3f}x [{:.3f}, {:.3f}] (CPU {:.3f}x)  "
        "{}\n",
        c.name, limit, c.pairs, c.one_over_off, c.one_q1, c.one_q3, c.one_cpu_over_off,
        kObserveBatch, c.batch_over_off, c.batch_q1, c.batch_q3, c.batch_cpu_over_off,
        Verdict(c.one_over_off <= limit && c.batch_over_off <= limit));
  }
  for (const CallgrindFigures::Config& c : observe_instructions.configs) {
    if (c.name == "off") continue;
    fmt::print(
        "  {} server instructions per frame / off (callgrind; whole process, application "
        "path): one character {:.4f}x, {:.4f}x; {} characters {:.4f}x, {:.4f}x\n",
        c.name, c.one_over_off, c.one_app_over_off, kObserveBatch, c.batch_over_off,
        c.batch_app_over_off);
  }
  fmt::print("\nerrors: {}\n", network.errors);

  // ---- JSON
  if (!options.json_path.empty()) {
    Json j;
    j["echo_rtt_us"] = Rtt(network.echo);
    j["stream_rtt_us"] = Rtt(network.stream);
    j["batch"] = Json::array();
    for (const NetworkFigures::Batch& b : network.batches) {
      j["batch"].push_back(
          {{"characters", b.characters},
           {"form", WireFormName(b.form)},
           {"probe_count", b.probes > 0 ? b.probes : static_cast<int>(defaults.probe_count)},
           {"rtt_us", Rtt(b.rtt)},
           {"feet_per_s", b.feet_per_s}});
    }
    j["solver"] = Json::array();
    for (const SolverFigures& s : solver) {
      j["solver"].push_back(
          {{"algorithm", s.algorithm}, {"probes", s.probes}, {"feet_per_s", s.feet_per_s}});
    }
    j["embree"] = {{"rtcIntersect1", {{"rays_per_s", rays.embree1_rays_per_s}}},
                   {"packet", {{"rays_per_s", rays.embree8_rays_per_s}}}};
    j["bullet"] = {{"rays_per_s", rays.bullet_rays_per_s}};
    j["level_build"] = Json::array();
    for (const BuildFigures& b : builds) {
      j["level_build"].push_back({{"triangles", b.triangles},
                                  {"build_ms", b.build_ms},
                                  {"bytes_per_triangle", b.resident_bytes_per_triangle}});
    }
    j["machine"] = {{"cpu_model", machine.cpu_model},
                    {"cores", machine.cores},
                    {"grpc_version", machine.grpc_version},
                    {"embree_version", machine.embree_version}};
    j["ratios"] = {{"stream_over_echo_p50", network.stream_over_echo_p50},
                   {"solver_over_embree_min", min_solver_ratio},
                   {"solver_over_embree_level_flags_min", min_solver_ratio_level_flags},
                   {"embree_over_bullet", rays.embree1_over_bullet},
                   {"embree_packet_over_bullet", rays.embree8_over_bullet}};
    Json details;
    details["quick"] = options.quick;
    details["level"] = {{"name", w.level_name}, {"triangles", w.mesh.triangle_count()}};
    details["load_average_at_start"] = machine.load_average;
    details["memory_bytes"] = machine.memory_bytes;
    details["protobuf_version"] = machine.protobuf_version;
    details["server"] = "in-process service::Server on 127.0.0.1:0, sync client ping-pong";
    details["batch_settings"] = {
        {"algorithm", options.algorithm.empty() ? "server default" : options.algorithm},
        {"probe_count",
         options.probes > 0 ? options.probes : static_cast<int>(defaults.probe_count)}};
    details["echo_with_sync_service_rtt_us"] = Rtt(network.echo_with_sync);
    details["echo_with_sync_service_over_echo_p50"] = network.echo_with_sync_over_echo_p50;
    details["cpu_us_per_round_trip"] = {{"echo", network.echo_cpu_us},
                                        {"stream", network.stream_cpu_us},
                                        {"echo_with_sync_service", network.echo_with_sync_cpu_us}};
    details["frame_bytes"] = {{"pose_frame", network.pose_frame_bytes},
                              {"correction_frame", network.correction_frame_bytes}};
    details["batch"] = Json::array();
    for (const NetworkFigures::Batch& b : network.batches) {
      details["batch"].push_back({{"characters", b.characters},
                                  {"form", WireFormName(b.form)},
                                  {"server_time_us_p50", b.server_time_us_p50},
                                  {"echo_rtt_us", Rtt(b.echo_rtt)},
                                  {"request_bytes", b.request_bytes},
                                  {"answer_bytes", b.answer_bytes}});
    }
    details["solver"] = Json::array();
    std::vector<const SolverFigures*> all;
    for (const SolverFigures& s : solver) all.push_back(&s);
    all.push_back(&stateful);
    for (const SolverFigures* s : all) {
      details["solver"].push_back(
          {{"algorithm", s->algorithm},
           {"probes", s->probes},
           {"stateful", s->stateful},
           {"feet_per_s", s->feet_per_s},
           {"rays_per_foot", s->rays_per_foot},
           {"solver_rays_per_s", s->solver_rays_per_s},
           {"raw_embree_rays_per_s", s->raw_rays_per_s},
           {"solver_over_embree", s->solver_over_embree},
           {"raw_embree_level_flags_rays_per_s", s->raw_level_flags_rays_per_s},
           {"solver_over_embree_level_flags", s->solver_over_embree_level_flags},
           {"raw_embree_intersect1_rays_per_s", s->raw1_rays_per_s},
           {"raw_embree_packets_rays_per_s", s->raw8_rays_per_s}});
    }
    details["rays"] = {{"count", rays.rays},
                       {"level_cast_rays_per_s", rays.level_rays_per_s},
                       {"packet_level_flags_rays_per_s", rays.embree8_level_flags_rays_per_s},
                       {"embree_hits", rays.embree_hits},
                       {"bullet_hits", rays.bullet_hits}};
    details["level_build"] = Json::array();
    for (const BuildFigures& b : builds) {
      details["level_build"].push_back(
          {{"triangles", b.triangles},
           {"resident_bytes_per_triangle", b.resident_bytes_per_triangle},
           {"embree_counted_bytes_per_triangle", b.embree_bytes_per_triangle}});
    }
    details["codec_ns_per_foot"] = Json::array();
    for (const CodecFigures& c : codec) {
      details["codec_ns_per_foot"].push_back(
          {{"form", WireFormName(c.form)},
           {"characters", c.characters},
           {"client_serialize", c.client_serialize_ns},
           {"server_parse_heap", c.server_parse_ns},
           {"server_parse_arena", c.server_parse_arena_ns},
           {"server_decode", c.server_decode_ns},
           {"server_encode", c.server_encode_ns},
           {"server_encode_after_clear", c.server_encode_clear_ns},
           {"server_serialize", c.server_serialize_ns},
           {"client_parse", c.client_parse_ns}});
    }
    details["frame_split_1000_characters"] = Json::array();
    for (const PoolFigures& p : pool) {
      details["frame_split_1000_characters"].push_back(
          {{"probes", p.probes}, {"inline_us", p.inline_us}, {"worker_pool_us", p.pool_us}});
    }
    details["moving"] = {{"parts", moving.parts},
                         {"characters", moving.characters},
                         {"static_frame_us", moving.static_frame_us},
                         {"moving_frame_us", moving.moving_frame_us},
                         {"recommit_us", moving.recommit_us},
                         {"moving_over_static", moving.moving_over_static},
                         {"thousand_parts_level_bytes", moving.parts_level_bytes},
                         {"thousand_static_level_bytes", moving.static_level_bytes},
                         {"thousand_parts_top_level_bytes", moving.posed_top_level_bytes}};
    details["errors"] = network.errors;
    details["observe"] = {{"batch_characters", kObserveBatch},
                          {"scrapes", observe_figures.scrapes},
                          {"viewer_event_bytes", observe_figures.viewer_events_bytes},
                          {"configs", Json::array()}};
    for (const ObserveFigures::Config& c : observe_figures.configs) {
      details["observe"]["configs"].push_back(
          {{"name", c.name},
           {"one_character_rtt_us", Rtt(c.one)},
           {"batch_rtt_us", Rtt(c.batch)},
           {"one_character_over_off_p50", c.one_over_off},
           {"batch_over_off_p50", c.batch_over_off},
           {"one_character_cpu_us", c.one_cpu_us},
           {"batch_cpu_us", c.batch_cpu_us},
           {"one_character_cpu_over_off", c.one_cpu_over_off},
           {"batch_cpu_over_off", c.batch_cpu_over_off},
           {"pairs", c.pairs},
           {"one_character_over_off_quartiles", {c.one_q1, c.one_q3}},
           {"batch_over_off_quartiles", {c.batch_q1, c.batch_q3}},
           {"one_character_cpu_over_off_quartiles", {c.one_cpu_q1, c.one_cpu_q3}},
           {"batch_cpu_over_off_quartiles", {c.batch_cpu_q1, c.batch_cpu_q3}}});
    }
    details["observe"]["callgrind"] = {{"one_character_frames", observe_instructions.one_frames},
                                       {"batch_frames", observe_instructions.batch_frames},
                                       {"note", observe_instructions.note},
                                       {"configs", Json::array()}};
    for (const CallgrindFigures::Config& c : observe_instructions.configs) {
      details["observe"]["callgrind"]["configs"].push_back(
          {{"name", c.name},
           {"one_character_instructions", c.one_ir},
           {"batch_instructions", c.batch_ir},
           {"one_character_over_off", c.one_over_off},
           {"batch_over_off", c.batch_over_off},
           {"one_character_application_instructions", c.one_app_ir},
           {"batch_application_instructions", c.batch_app_ir},
           {"one_character_application_over_off", c.one_app_over_off},
           {"batch_application_over_off", c.batch_app_over_off}});
    }
    j["details"] = details;
    std::ofstream(options.json_path) << j.dump(2) << "\n";
  }
  return network.errors == 0 ? 0 : 1;
}

}  // namespace
}  // namespace footfall::bench

int main(int argc, char** argv) {
  footfall::bench::Options options;
  CLI::App app{"footfall-bench: footfall beside raw gRPC, raw Embree and Bullet, one run"};
  app.add_option("--json", options.json_path, "write the figures as JSON to this file");
  app.add_flag("--quick", options.quick, "a few seconds: fewer iterations, small levels only");
  app.add_option("--level", options.level_path,
                 "OBJ/glTF level to measure on (default: nav_test.obj from FOOTFALL_DATA_DIR, "
                 "else the embedded demo level)");
  app.add_option("--probes", options.probes, "probe_count for the stream and batch frames")
      ->check(CLI::IsMember({1, 3, 5}));
  app.add_option("--algorithm", options.algorithm, "algorithm for the stream and batch frames")
      ->check(CLI::IsMember({"ankle", "toes"}));
  app.add_option("--observe-rounds", options.observe_rounds,
                 "ABAB rounds of the observe section (metrics and viewer cost)")
      ->capture_default_str();
  app.add_flag("--observe-callgrind", options.observe_callgrind,
               "observe section: also count footfall-server's instructions per frame under "
               "valgrind's callgrind for each configuration (about a minute more)");
  app.add_option("--observe-server", options.observe_server,
                 "--observe-callgrind: the footfall-server binary (default: beside footfall-bench; "
                 "to compare two builds)");
  app.add_option(
      "--observe-callgrind-dir", options.observe_callgrind_dir,
      "--observe-callgrind: keep the dumps in this existing folder, CONFIG-one.callgrind "
      "and CONFIG-batch.callgrind (for callgrind_annotate)");
  app.add_option("--only", options.only, "run only these sections (for profiling)")
      ->check(CLI::IsMember({"rays", "solver", "codec", "network", "build", "observe", "moving"}))
      ->delimiter(',');
  app.add_option("--server-threads", options.server_threads,
                 "server worker threads (0 = hardware concurrency)");
  CLI11_PARSE(app, argc, argv);
  return footfall::bench::Run(options);
}

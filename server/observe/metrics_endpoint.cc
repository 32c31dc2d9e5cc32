#include "server/observe/metrics_endpoint.h"

#include <fmt/format.h>
#include <prometheus/collectable.h>
#include <prometheus/exposer.h>
#include <prometheus/metric_family.h>
#include <prometheus/text_serializer.h>
#include <unistd.h>

#include <chrono>
#include <exception>
#include <fstream>
#include <sstream>

namespace footfall::observe {
namespace {

using prometheus::ClientMetric;
using prometheus::MetricFamily;
using prometheus::MetricType;
using Labels = std::vector<ClientMetric::Label>;

MetricFamily Family(std::string name, std::string help, MetricType type) {
  MetricFamily family;
  family.name = std::move(name);
  family.help = std::move(help);
  family.type = type;
  return family;
}

void AddValue(MetricFamily* family, double value, Labels labels = {}) {
  ClientMetric& metric = family->metric.emplace_back();
  metric.label = std::move(labels);
  if (family->type == MetricType::Counter) {
    metric.counter.value = value;
  } else {
    metric.gauge.value = value;
  }
}

void AddHistogram(MetricFamily* family, const service::DurationHistogram::Snapshot& snapshot,
                  Labels labels = {}) {
  ClientMetric& metric = family->metric.emplace_back();
  metric.label = std::move(labels);
  uint64_t cumulative = 0;
  for (size_t i = 0; i < service::DurationHistogram::kBounds_s.size(); ++i) {
    cumulative += snapshot.counts[i];
    metric.histogram.bucket.push_back({cumulative, service::DurationHistogram::kBounds_s[i]});
  }
  cumulative += snapshot.counts.back();
  metric.histogram.bucket.push_back({cumulative, std::numeric_limits<double>::infinity()});
  metric.histogram.sample_count = cumulative;  // consistent with the buckets
  metric.histogram.sample_sum = snapshot.sum_s;
}

// Process numbers from /proc/self (Linux), the names of Prometheus's process collector.
void AddProcess(std::vector<MetricFamily>* out) {
  const double page_bytes = static_cast<double>(sysconf(_SC_PAGESIZE));
  double virtual_pages = 0;
  double resident_pages = 0;
  std::ifstream("/proc/self/statm") >> virtual_pages >> resident_pages;
  MetricFamily resident =
      Family("process_resident_memory_bytes", "Resident memory size in bytes.", MetricType::Gauge);
  AddValue(&resident, resident_pages * page_bytes);
  out->push_back(std::move(resident));
  MetricFamily virt =
      Family("process_virtual_memory_bytes", "Virtual memory size in bytes.", MetricType::Gauge);
  AddValue(&virt, virtual_pages * page_bytes);
  out->push_back(std::move(virt));

  // /proc/self/stat: fields 14 and 15 are utime and stime in clock ticks, 22 the start time in
  // ticks after boot; the command (field 2) may hold spaces, so parse after its ')'.
  std::ifstream stat_file("/proc/self/stat");
  std::string stat((std::istreambuf_iterator<char>(stat_file)), std::istreambuf_iterator<char>());
  const size_t close = stat.rfind(')');
  if (close == std::string::npos) return;
  std::istringstream fields(stat.substr(close + 2));
  std::string field;
  double utime = 0;
  double stime = 0;
  double start_ticks = 0;
  for (int index = 3; fields >> field; ++index) {
    if (index == 14) utime = std::stod(field);
    if (index == 15) stime = std::stod(field);
    if (index == 22) {
      start_ticks = std::stod(field);
      break;
    }
  }
  const double ticks = static_cast<double>(sysconf(_SC_CLK_TCK));
  MetricFamily cpu = Family("process_cpu_seconds_total",
                            "Total user and system CPU time spent in "
                            "seconds.",
                            MetricType::Counter);
  AddValue(&cpu, (utime + stime) / ticks);
  out->push_back(std::move(cpu));
  double uptime_s = 0;
  std::ifstream("/proc/uptime") >> uptime_s;
  const double now_s =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  MetricFamily start =
      Family("process_start_time_seconds", "Start time of the process since unix epoch in seconds.",
             MetricType::Gauge);
  AddValue(&start, now_s - uptime_s + start_ticks / ticks);
  out->push_back(std::move(start));
}

}  // namespace

class MetricsEndpoint::Collector final : public prometheus::Collectable {
 public:
  explicit Collector(service::Server* server) : server_(server) {}

  std::vector<MetricFamily> Collect() const override {
    std::vector<MetricFamily> out;
    CollectGrpc(&out);
    CollectFrames(&out);
    CollectLevels(&out);
    AddProcess(&out);
    return out;
  }

 private:
  void CollectGrpc(std::vector<MetricFamily>* out) const {
    const service::ServiceMetrics& m = *server_->metrics();
    MetricFamily started =
        Family("grpc_server_started_total", "Total number of RPCs started on the server.",
               MetricType::Counter);
    MetricFamily handled = Family("grpc_server_handled_total",
                                  "Total number of RPCs completed on the server, regardless of "
                                  "success or failure.",
                                  MetricType::Counter);
    MetricFamily seconds = Family("grpc_server_handling_seconds",
                                  "Histogram of response latency (seconds) of gRPC that had been "
                                  "application-level handled by the server.",
                                  MetricType::Histogram);
    for (const service::MethodMetrics* method : m.grpc.Methods()) {
      const Labels labels = {{"grpc_method", method->method},
                             {"grpc_service", method->service},
                             {"grpc_type", method->type}};
      AddValue(&started, static_cast<double>(method->started.load(std::memory_order_relaxed)),
               labels);
      for (size_t code = 0; code < service::kGrpcCodeCount; ++code) {
        const uint64_t count = method->handled[code].load(std::memory_order_relaxed);
        if (count == 0) continue;
        AddValue(&handled, static_cast<double>(count),
                 {{"grpc_code", service::GrpcCodeName(code)},
                  {"grpc_method", method->method},
                  {"grpc_service", method->service},
                  {"grpc_type", method->type}});
      }
      AddHistogram(&seconds, method->handling.Read(), labels);
    }
    out->push_back(std::move(started));
    out->push_back(std::move(handled));
    out->push_back(std::move(seconds));
  }

  void CollectFrames(std::vector<MetricFamily>* out) const {
    const service::ServiceMetrics& m = *server_->metrics();
    const service::PlacementStats& placement = server_->placement_stats();
    const char* rpcs[] = {"stream", "correct"};
    MetricFamily frames = Family("footfall_frames_solved_total",
                                 "Pose frames solved and answered, by RPC (stream: "
                                 "StreamCorrections, correct: Correct).",
                                 MetricType::Counter);
    MetricFamily characters =
        Family("footfall_characters_solved_total",
               "Characters solved (without their own error), by RPC.", MetricType::Counter);
    MetricFamily feet =
        Family("footfall_feet_solved_total", "Feet solved, by RPC.", MetricType::Counter);
    for (size_t rpc = 0; rpc < 2; ++rpc) {
      const Labels labels = {{"rpc", rpcs[rpc]}};
      AddValue(&frames, static_cast<double>(m.frames_solved[rpc].load(std::memory_order_relaxed)),
               labels);
      AddValue(&characters,
               static_cast<double>(m.characters_solved[rpc].load(std::memory_order_relaxed)),
               labels);
      AddValue(&feet, static_cast<double>(m.feet_solved[rpc].load(std::memory_order_relaxed)),
               labels);
    }
    out->push_back(std::move(frames));
    out->push_back(std::move(characters));
    out->push_back(std::move(feet));

    MetricFamily skipped = Family("footfall_frames_skipped_total",
                                  "Stream frames replaced by a newer one before being solved "
                                  "(latest wins).",
                                  MetricType::Counter);
    AddValue(&skipped, static_cast<double>(m.frames_skipped.load(std::memory_order_relaxed)));
    out->push_back(std::move(skipped));
    MetricFamily rays = Family("footfall_rays_cast_total",
                               "Rays the solver cast into levels (feet, footprints, body probes).",
                               MetricType::Counter);
    AddValue(&rays, static_cast<double>(m.rays_cast.load(std::memory_order_relaxed)));
    out->push_back(std::move(rays));
    MetricFamily frame_seconds = Family("footfall_frame_server_seconds",
                                        "Server time per frame, from its arrival to its answer "
                                        "(the answer's server_time_us), seconds.",
                                        MetricType::Histogram);
    AddHistogram(&frame_seconds, m.frame_server_seconds.Read());
    out->push_back(std::move(frame_seconds));

    MetricFamily errors = Family("footfall_errors_total",
                                 "Errors answered inside successful calls, by scope (frame: a "
                                 "CorrectionFrame.error, character: a character's own error) and "
                                 "gRPC code. Failed calls are in grpc_server_handled_total.",
                                 MetricType::Counter);
    for (size_t code = 0; code < service::kGrpcCodeCount; ++code) {
      const uint64_t frame_errors = m.frame_errors[code].load(std::memory_order_relaxed);
      const uint64_t character_errors = m.character_errors[code].load(std::memory_order_relaxed);
      if (frame_errors > 0 || code == 3) {
        AddValue(&errors, static_cast<double>(frame_errors),
                 {{"code", service::GrpcCodeName(code)}, {"scope", "frame"}});
      }
      if (character_errors > 0 || code == 3) {
        AddValue(&errors, static_cast<double>(character_errors),
                 {{"code", service::GrpcCodeName(code)}, {"scope", "character"}});
      }
    }
    out->push_back(std::move(errors));

    MetricFamily streams =
        Family("footfall_open_streams", "StreamCorrections streams open.", MetricType::Gauge);
    AddValue(&streams, static_cast<double>(placement.active_streams.load()));
    out->push_back(std::move(streams));
    MetricFamily opened = Family("footfall_streams_opened_total",
                                 "StreamCorrections streams admitted.", MetricType::Counter);
    AddValue(&opened, static_cast<double>(placement.streams_opened.load()));
    out->push_back(std::move(opened));
    MetricFamily tracked =
        Family("footfall_tracked_characters",
               "Characters whose state (locks, smoothing) open streams hold.", MetricType::Gauge);
    AddValue(&tracked, static_cast<double>(m.tracked_characters.load(std::memory_order_relaxed)));
    out->push_back(std::move(tracked));
  }

  void CollectLevels(std::vector<MetricFamily>* out) const {
    const std::vector<level::LevelInfo> levels = server_->levels().List();
    MetricFamily loaded = Family("footfall_levels_loaded", "Levels served.", MetricType::Gauge);
    AddValue(&loaded, static_cast<double>(levels.size()));
    out->push_back(std::move(loaded));
    MetricFamily triangles =
        Family("footfall_level_triangles", "Triangles of each level served.", MetricType::Gauge);
    MetricFamily bytes = Family("footfall_level_memory_bytes",
                                "Memory of each level served (Embree scene and side tables), "
                                "bytes.",
                                MetricType::Gauge);
    MetricFamily version =
        Family("footfall_level_version", "Version of each level served (1 + replaces).",
               MetricType::Gauge);
    for (const level::LevelInfo& info : levels) {
      const Labels labels = {{"level", info.level_id}};
      AddValue(&triangles, static_cast<double>(info.triangle_count), labels);
      AddValue(&bytes, static_cast<double>(info.memory_bytes), labels);
      AddValue(&version, static_cast<double>(info.version), labels);
    }
    out->push_back(std::move(triangles));
    out->push_back(std::move(bytes));
    out->push_back(std::move(version));

    const service::LevelStats& stats = server_->level_stats();
    const auto counter = [&](const char* name, const char* help, uint64_t value) {
      MetricFamily family = Family(name, help, MetricType::Counter);
      AddValue(&family, static_cast<double>(value));
      out->push_back(std::move(family));
    };
    counter("footfall_level_loads_total", "LoadLevel calls that committed a level version.",
            stats.loads_committed.load());
    counter("footfall_level_uploads_total", "UploadLevel calls that committed a level version.",
            stats.uploads_committed.load());
    counter("footfall_level_reloads_total",
            "Loads and uploads that replaced a level already served.", stats.reloads.load());
    counter("footfall_level_uploads_abandoned_total",
            "Uploads cancelled, timed out or broken (nothing committed).",
            stats.uploads_abandoned.load());
  }

  service::Server* server_;
};

bool SplitHostPort(const std::string& address, std::string* host, int* port) {
  const size_t colon = address.rfind(':');
  std::string port_text = colon == std::string::npos ? address : address.substr(colon + 1);
  *host = colon == std::string::npos ? "" : address.substr(0, colon);
  if (host->empty()) *host = "127.0.0.1";
  if (host->size() > 2 && host->front() == '[' && host->back() == ']') {
    *host = host->substr(1, host->size() - 2);
  }
  if (port_text.empty() || port_text.size() > 5 ||
      port_text.find_first_not_of("0123456789") != std::string::npos) {
    return false;
  }
  *port = std::stoi(port_text);
  return *port <= 65535;
}

core::StatusOr<std::unique_ptr<MetricsEndpoint>> MetricsEndpoint::Start(const std::string& address,
                                                                        service::Server* server) {
  std::string host;
  int port = 0;
  if (!SplitHostPort(address, &host, &port)) {
    return core::InvalidArgument(
        fmt::format("--metrics '{}': expected host:port (port 0 picks one)", address));
  }
  if (server->metrics() == nullptr) {
    return core::Status(core::StatusCode::kInternal,
                        "the server was started without record_metrics");
  }
  std::unique_ptr<MetricsEndpoint> endpoint(new MetricsEndpoint());
  endpoint->collector_ = std::make_shared<Collector>(server);
  const std::string bind = host.find(':') != std::string::npos ? fmt::format("[{}]:{}", host, port)
                                                               : fmt::format("{}:{}", host, port);
  try {
    endpoint->exposer_ = std::make_unique<prometheus::Exposer>(bind, 2);
  } catch (const std::exception& e) {
    return core::Status(core::StatusCode::kUnavailable,
                        fmt::format("--metrics {}: cannot listen: {}", address, e.what()));
  }
  endpoint->exposer_->RegisterCollectable(endpoint->collector_);
  const std::vector<int> ports = endpoint->exposer_->GetListeningPorts();
  endpoint->port_ = ports.empty() ? port : ports.front();
  endpoint->address_ = host.find(':') != std::string::npos
                           ? fmt::format("[{}]:{}", host, endpoint->port_)
                           : fmt::format("{}:{}", host, endpoint->port_);
  return endpoint;
}

MetricsEndpoint::~MetricsEndpoint() = default;

std::string MetricsEndpoint::Render() const {
  return prometheus::TextSerializer().Serialize(collector_->Collect());
}

}  // namespace footfall::observe

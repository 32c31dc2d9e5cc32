#include "server/observe/viewer_server.h"

#include <civetweb.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <thread>
#include <vector>

#include "server/observe/metrics_endpoint.h"
#include "server/observe/viewer_page.h"

namespace footfall::observe {
namespace {

using Clock = std::chrono::steady_clock;

// Level blob layout (little-endian): "FFLV", u32 vertex_count, u32 triangle_count, f32 x y z per
// vertex (world, meters), u32 three indices per triangle, u8 layer per triangle.
constexpr char kLevelMagic[4] = {'F', 'F', 'L', 'V'};

bool ReadFile(const std::filesystem::path& path, std::string* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  out->assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return true;
}

void Send(mg_connection* conn, int status, const char* type, const std::string& body,
          const char* cache = "no-store") {
  mg_printf(conn,
            "HTTP/1.1 %d %s\r\nContent-Type: %s\r\nContent-Length: %zu\r\nCache-Control: %s\r\n"
            "Connection: close\r\n\r\n",
            status, mg_get_response_code_text(conn, status), type, body.size(), cache);
  mg_write(conn, body.data(), body.size());
}

std::string QueryVar(mg_connection* conn, const char* name) {
  const mg_request_info* request = mg_get_request_info(conn);
  if (request->query_string == nullptr) return {};
  char value[256];
  const int n = mg_get_var(request->query_string, std::strlen(request->query_string), name, value,
                           sizeof(value));
  return n < 0 ? std::string() : std::string(value, static_cast<size_t>(n));
}

std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += fmt::format("\\u{:04x}", static_cast<unsigned>(c));
    } else {
      out += c;
    }
  }
  return out + "\"";
}

// Numbers go out as integers in fixed units (kLengthScale per meter, kWeightScale per unit of a
// weight; unit quaternions and normals with kLengthScale), written with std::to_chars instead of
// fmt's fixed-point floats: a 1,000-character frame holds about 60,000 numbers, and serializing one
// shown frame went from 9.7 M to 4.5 M instructions (callgrind, docs/PERFORMANCE.md). The page
// divides them back (viewer.js decodeFrame).
constexpr double kLengthScale = 1e4;  // 0.1 mm, as the former "{:.4f}" meters
constexpr double kWeightScale = 1e3;

// Writes JSON numbers as integers (`value` * `scale`, rounded, clamped to +-2^53, the range a
// JS number holds exactly) straight into a buffer sized for the worst case by the caller.
class FixedWriter {
 public:
  // Characters at most one number takes ("-9007199254740992", "18446744073709551615").
  static constexpr size_t kMaxNumber = 21;
  explicit FixedWriter(char* at) : at_(at) {}
  template <typename Integer>
  void Int(Integer value) {
    at_ = std::to_chars(at_, at_ + kMaxNumber, value).ptr;
  }
  void Fixed(float value, double scale) {
    constexpr double kLimit = 9007199254740992.0;  // 2^53
    const double scaled = static_cast<double>(value) * scale;
    // NaN fails both comparisons and is written as 0.
    const double clamped = scaled > -kLimit ? (scaled < kLimit ? scaled : kLimit) : -kLimit;
    Int(scaled == scaled ? static_cast<int64_t>(clamped + (clamped < 0 ? -0.5 : 0.5)) : 0);
  }
  void Vec(const glm::vec3& v) {
    Fixed(v.x, kLengthScale);
    Char(',');
    Fixed(v.y, kLengthScale);
    Char(',');
    Fixed(v.z, kLengthScale);
  }
  void Quat(const glm::quat& q) {
    for (const float c : {q.x, q.y, q.z, q.w}) {
      Char(',');
      Fixed(c, kLengthScale);
    }
  }
  void Char(char c) { *at_++ = c; }
  void Text(std::string_view text) {
    std::memcpy(at_, text.data(), text.size());
    at_ += text.size();
  }
  char* at() const { return at_; }

 private:
  char* at_;
};

// Characters: [id (string), root x y z, pelvis offset x y z, first foot, foot count, error 0/1].
// Feet: [animated x y z, target x y z, ground x y z, normal x y z, ray origin x y z, ray length,
// weight, contact, grounded 0/1, locked 0/1, animated rotation x y z w, corrected rotation x y z
// w]. World frame; lengths in 1/"scale"[0] meters, normals and rotations in 1/"scale"[0], weights
// in 1/"scale"[1].
std::string ToJson(uint64_t stream_id, const service::FeedFrame& frame) {
  std::string out = fmt::format(
      "{{\"stream\":{},\"seq\":{},\"frame_id\":{},\"time_s\":{:.4f},\"level\":{},"
      "\"level_version\":{},\"server_time_us\":{},\"scale\":[{},{}],\"characters\":[",
      stream_id, frame.sequence, frame.frame_id, frame.time_s, JsonString(frame.level_id),
      frame.level_version, frame.server_time_us, kLengthScale, kWeightScale);
  // Worst case: 9 numbers and 16 other characters per character, 29 numbers and 32 per foot.
  const size_t header = out.size();
  out.resize(header + frame.characters.size() * (9 * FixedWriter::kMaxNumber + 16) +
             frame.feet.size() * (29 * FixedWriter::kMaxNumber + 32) + 16);
  FixedWriter w(out.data() + header);
  for (size_t i = 0; i < frame.characters.size(); ++i) {
    const service::FeedCharacter& c = frame.characters[i];
    w.Text(i ? ",[\"" : "[\"");
    w.Int(c.character_id);
    w.Text("\",");
    w.Vec(c.root_m);
    w.Char(',');
    w.Vec(c.pelvis_offset_m);
    w.Char(',');
    w.Int(c.first_foot);
    w.Char(',');
    w.Int(c.foot_count);
    w.Text(c.error ? ",1]" : ",0]");
  }
  w.Text("],\"feet\":[");
  for (size_t i = 0; i < frame.feet.size(); ++i) {
    const service::FeedFoot& f = frame.feet[i];
    w.Text(i ? ",[" : "[");
    for (const glm::vec3* v :
         {&f.animated_m, &f.target_m, &f.ground_point_m, &f.ground_normal, &f.ray_origin_m}) {
      w.Vec(*v);
      w.Char(',');
    }
    w.Fixed(f.ray_length_m, kLengthScale);
    w.Char(',');
    w.Fixed(f.weight, kWeightScale);
    w.Char(',');
    w.Fixed(f.contact, kWeightScale);
    w.Text(f.grounded ? ",1" : ",0");
    w.Text(f.locked ? ",1" : ",0");
    w.Quat(f.animated_rotation);
    w.Quat(f.target_rotation);
    w.Char(']');
  }
  w.Text("]}");
  out.resize(static_cast<size_t>(w.at() - out.data()));
  return out;
}

}  // namespace

core::StatusOr<std::unique_ptr<ViewerServer>> ViewerServer::Start(const ViewerOptions& options,
                                                                  service::Server* server) {
  std::string host;
  int port = 0;
  if (!SplitHostPort(options.address, &host, &port)) {
    return core::InvalidArgument(
        fmt::format("--viewer '{}': expected host:port (port 0 picks one)", options.address));
  }
  if (server->feed() == nullptr) {
    return core::Internal("the server was started without frame_feed");
  }
  std::unique_ptr<ViewerServer> viewer(new ViewerServer());
  viewer->server_ = server;
  viewer->options_ = options;
  if (!ReadFile(options.three_dir / "three.min.js", &viewer->three_js_)) {
    return core::InvalidArgument(
        fmt::format("--viewer-three-dir {}: no three.min.js there (Debian package libjs-three)",
                    options.three_dir.string()));
  }
  // OrbitControls is optional: the page falls back to its own mouse orbit without it.
  ReadFile(options.three_dir / "examples/js/controls/OrbitControls.js",
           &viewer->orbit_controls_js_);

  const std::string ports = host.find(':') != std::string::npos ? fmt::format("[{}]:{}", host, port)
                                                                : fmt::format("{}:{}", host, port);
  const std::string threads = std::to_string(kMaxEventStreams + 8);
  const std::string timeout = std::to_string(kWriteTimeout_ms);
  const char* config[] = {
      "listening_ports", ports.c_str(),       "num_threads", threads.c_str(), "request_timeout_ms",
      timeout.c_str(),   "enable_keep_alive", "no",          nullptr};
  mg_callbacks callbacks{};
  viewer->context_ = mg_start(&callbacks, viewer.get(), config);
  if (viewer->context_ == nullptr) {
    return core::Status(core::StatusCode::kUnavailable,
                        fmt::format("--viewer {}: cannot listen", options.address));
  }
  mg_set_request_handler(viewer->context_, "/api/levels", &ViewerServer::HandleLevels,
                         viewer.get());
  mg_set_request_handler(viewer->context_, "/api/level$", &ViewerServer::HandleLevel, viewer.get());
  mg_set_request_handler(viewer->context_, "/api/streams", &ViewerServer::HandleStreams,
                         viewer.get());
  mg_set_request_handler(viewer->context_, "/api/events", &ViewerServer::HandleEvents,
                         viewer.get());
  mg_set_request_handler(viewer->context_, "/", &ViewerServer::HandleStatic, viewer.get());
  mg_server_port listening[4];
  const int count = mg_get_server_ports(viewer->context_, 4, listening);
  viewer->port_ = count > 0 ? listening[0].port : port;
  viewer->address_ = host.find(':') != std::string::npos
                         ? fmt::format("[{}]:{}", host, viewer->port_)
                         : fmt::format("{}:{}", host, viewer->port_);
  return viewer;
}

ViewerServer::~ViewerServer() {
  stopping_.store(true);
  if (context_ != nullptr) mg_stop(context_);
}

int ViewerServer::HandleStatic(mg_connection* conn, void* data) {
  auto* self = static_cast<ViewerServer*>(data);
  const std::string uri = mg_get_request_info(conn)->local_uri;
  if (uri == "/" || uri == "/index.html") {
    Send(conn, 200, "text/html; charset=utf-8", kViewerIndexHtml);
  } else if (uri == "/viewer.js") {
    Send(conn, 200, "text/javascript; charset=utf-8", kViewerJs);
  } else if (uri == "/three.min.js") {
    Send(conn, 200, "text/javascript; charset=utf-8", self->three_js_, "max-age=3600");
  } else if (uri == "/OrbitControls.js") {
    Send(conn, 200, "text/javascript; charset=utf-8", self->orbit_controls_js_, "max-age=3600");
  } else {
    Send(conn, 404, "text/plain", "not found\n");
  }
  return 200;
}

int ViewerServer::HandleLevels(mg_connection* conn, void* data) {
  auto* self = static_cast<ViewerServer*>(data);
  std::string json = "[";
  bool first = true;
  for (const level::LevelInfo& info : self->server_->levels().List()) {
    json += fmt::format(
        "{}{{\"id\":{},\"version\":{},\"triangles\":{},\"vertices\":{},\"bounds_min\":[{},{},{}],"
        "\"bounds_max\":[{},{},{}],\"parts\":{}}}",
        first ? "" : ",", JsonString(info.level_id), info.version, info.triangle_count,
        info.vertex_count, info.bounds_min.x, info.bounds_min.y, info.bounds_min.z,
        info.bounds_max.x, info.bounds_max.y, info.bounds_max.z, info.part_ids.size());
    first = false;
  }
  Send(conn, 200, "application/json", json + "]");
  return 200;
}

std::shared_ptr<const std::string> ViewerServer::LevelBlob(const std::string& level_id) {
  std::shared_ptr<const level::Level> level = server_->levels().Get(level_id);
  if (!level) return nullptr;
  {
    std::lock_guard lock(cache_mutex_);
    auto found = level_cache_.find(level_id);
    if (found != level_cache_.end() && found->second.first == level->info().version) {
      return found->second.second;
    }
  }
  std::vector<float> positions;
  std::vector<uint32_t> indices;
  std::vector<uint8_t> layers;
  level->ExportMesh(&positions, &indices, &layers);
  const auto vertex_count = static_cast<uint32_t>(positions.size() / 3);
  const auto triangle_count = static_cast<uint32_t>(layers.size());
  auto blob = std::make_shared<std::string>();
  blob->append(kLevelMagic, 4);
  blob->append(reinterpret_cast<const char*>(&vertex_count), 4);
  blob->append(reinterpret_cast<const char*>(&triangle_count), 4);
  blob->append(reinterpret_cast<const char*>(positions.data()), positions.size() * 4);
  blob->append(reinterpret_cast<const char*>(indices.data()), indices.size() * 4);
  blob->append(reinterpret_cast<const char*>(layers.data()), layers.size());
  std::lock_guard lock(cache_mutex_);
  level_cache_[level_id] = {level->info().version, blob};
  return blob;
}

int ViewerServer::HandleLevel(mg_connection* conn, void* data) {
  auto* self = static_cast<ViewerServer*>(data);
  const std::string id = QueryVar(conn, "id");
  std::shared_ptr<const std::string> blob = self->LevelBlob(id);
  if (!blob) {
    Send(conn, 404, "text/plain", fmt::format("level {} is not loaded\n", JsonString(id)));
  } else {
    Send(conn, 200, "application/octet-stream", *blob);
  }
  return 200;
}

int ViewerServer::HandleStreams(mg_connection* conn, void* data) {
  auto* self = static_cast<ViewerServer*>(data);
  const std::vector<service::FeedStreamInfo> streams = self->server_->feed()->Streams();
  std::string json = "[";
  for (size_t i = 0; i < streams.size(); ++i) {
    const service::FeedStreamInfo& s = streams[i];
    json += fmt::format(
        "{}{{\"id\":{},\"peer\":{},\"level\":{},\"frames\":{},\"characters\":{},"
        "\"rate_hz\":{:.1f},\"server_time_ms\":{:.3f},\"answer_ms\":{:.3f},\"watchers\":{}}}",
        i ? "," : "", s.stream_id, JsonString(s.peer), JsonString(s.level_id), s.frames,
        s.characters, s.rate_hz, s.server_time_ms, s.answer_ms, s.watchers);
  }
  {
    // Forget the cached frames of streams that are gone.
    std::lock_guard lock(self->cache_mutex_);
    std::erase_if(self->frame_cache_, [&](const auto& item) {
      return std::none_of(streams.begin(), streams.end(), [&](const service::FeedStreamInfo& s) {
        return s.stream_id == item.first;
      });
    });
  }
  Send(conn, 200, "application/json", json + "]");
  return 200;
}

int ViewerServer::HandleEvents(mg_connection* conn, void* data) {
  return static_cast<ViewerServer*>(data)->Events(conn);
}

std::shared_ptr<const std::string> ViewerServer::FrameJson(uint64_t stream_id,
                                                           service::FrameFeed::Entry& entry,
                                                           uint64_t after, uint64_t* sequence) {
  std::shared_ptr<CachedFrame> cached;
  {
    std::lock_guard lock(cache_mutex_);
    auto& slot = frame_cache_[stream_id];
    if (!slot) slot = std::make_shared<CachedFrame>();
    cached = slot;
  }
  std::lock_guard lock(cached->mutex);
  service::FeedFrame frame;
  if (entry.Read(cached->sequence, &frame)) {
    cached->sequence = frame.sequence;
    cached->json = std::make_shared<const std::string>(ToJson(stream_id, frame));
  }
  if (cached->sequence <= after || !cached->json) return nullptr;
  *sequence = cached->sequence;
  return cached->json;
}

int ViewerServer::Events(mg_connection* conn) {
  const std::string stream_text = QueryVar(conn, "stream");
  uint64_t stream_id = 0;
  try {
    stream_id = std::stoull(stream_text);
  } catch (const std::exception&) {
    Send(conn, 400, "text/plain", "stream: expected a stream id (GET /api/streams)\n");
    return 400;
  }
  std::shared_ptr<service::FrameFeed::Entry> entry = server_->feed()->Find(stream_id);
  if (!entry) {
    Send(conn, 404, "text/plain", fmt::format("stream {} is not open\n", stream_id));
    return 404;
  }
  if (event_streams_.fetch_add(1) >= kMaxEventStreams) {
    event_streams_.fetch_sub(1);
    Send(conn, 503, "text/plain",
         fmt::format("{} viewers are watching already\n", kMaxEventStreams));
    return 503;
  }
  mg_printf(conn,
            "HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nCache-Control: no-store\r\n"
            "Connection: close\r\n\r\n: footfall stream %llu\n\n",
            static_cast<unsigned long long>(stream_id));
  entry->Watch();
  uint64_t sent = 0;
  Clock::time_point last_write = Clock::now();
  Clock::time_point last_check = last_write;
  while (!stopping_.load()) {
    uint64_t sequence = 0;
    std::shared_ptr<const std::string> json = FrameJson(stream_id, *entry, sent, &sequence);
    const Clock::time_point now = Clock::now();
    if (json) {
      sent = sequence;
      if (mg_write(conn, "data: ", 6) <= 0 || mg_write(conn, json->data(), json->size()) <= 0 ||
          mg_write(conn, "\n\n", 2) <= 0) {
        break;  // the browser went away or stopped reading for kWriteTimeout_ms
      }
      last_write = now;
    } else if (now - last_write > std::chrono::seconds(1)) {
      if (mg_write(conn, ": ping\n\n", 8) <= 0) break;  // notices a closed browser
      last_write = now;
    }
    if (now - last_check > std::chrono::milliseconds(250)) {
      last_check = now;
      if (!server_->feed()->Find(stream_id)) {
        mg_write(conn, "event: end\ndata: {}\n\n", 21);
        break;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  entry->Unwatch();
  event_streams_.fetch_sub(1);
  return 200;
}

}  // namespace footfall::observe

// ViewerServer: the live viewer over HTTP (civetweb). Serves the page (index.html and viewer.js
// built into the binary; three.js and its OrbitControls from Debian's libjs-three folder), and:
//   GET /api/levels              levels served (JSON)
//   GET /api/level?id=ID         one level's triangles (binary, see viewer_server.cc)
//   GET /api/streams             open streams with their rate and times (JSON)
//   GET /api/events?stream=N     server-sent events: one JSON frame per `data:` line
// Frames come from the server's FrameFeed (a bounded ring per stream, try_lock on the engine's
// side): a viewer never makes an engine wait. Each event stream runs on its own civetweb thread;
// one that cannot write for kWriteTimeout_ms (a browser that stopped reading) is closed, and at
// most kMaxEventStreams are open at once (more get 503).
#pragma once

#include <atomic>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "server/core/status.h"
#include "server/service/server.h"

struct mg_context;
struct mg_connection;

namespace footfall::observe {

struct ViewerOptions {
  std::string address = "127.0.0.1:8080";  // host:port (port 0 picks one); loopback by default
  std::filesystem::path three_dir = "/usr/share/javascript/three";  // Debian libjs-three
};

class ViewerServer {
 public:
  static constexpr int kMaxEventStreams = 32;
  static constexpr int kWriteTimeout_ms = 5000;

  // `server` must outlive the viewer and have been started with frame_feed. INVALID_ARGUMENT for
  // a malformed address or a three_dir without three.min.js; UNAVAILABLE when it cannot listen.
  static core::StatusOr<std::unique_ptr<ViewerServer>> Start(const ViewerOptions& options,
                                                             service::Server* server);
  // Ends the event streams (each within one poll, 20 ms) and stops listening.
  ~ViewerServer();

  const std::string& address() const { return address_; }
  int port() const { return port_; }
  // Event streams open now.
  int event_streams() const { return event_streams_.load(); }

 private:
  ViewerServer() = default;
  static int HandleStatic(mg_connection* conn, void* self);
  static int HandleLevels(mg_connection* conn, void* self);
  static int HandleLevel(mg_connection* conn, void* self);
  static int HandleStreams(mg_connection* conn, void* self);
  static int HandleEvents(mg_connection* conn, void* self);
  int Events(mg_connection* conn);
  // The JSON of the newest frame of `stream_id` above `after`; null when there is none. One
  // serialization per frame whatever the number of viewers.
  std::shared_ptr<const std::string> FrameJson(uint64_t stream_id, service::FrameFeed::Entry& entry,
                                               uint64_t after, uint64_t* sequence);
  // The binary mesh of a level version, built once.
  std::shared_ptr<const std::string> LevelBlob(const std::string& level_id);

  service::Server* server_ = nullptr;
  ViewerOptions options_;
  std::string three_js_;
  std::string orbit_controls_js_;
  mg_context* context_ = nullptr;
  std::string address_;
  int port_ = 0;
  std::atomic<bool> stopping_{false};
  std::atomic<int> event_streams_{0};

  struct CachedFrame {
    std::mutex mutex;  // one serializer per stream at a time
    uint64_t sequence = 0;
    std::shared_ptr<const std::string> json;
  };
  std::mutex cache_mutex_;                                        // guards the two maps
  std::map<uint64_t, std::shared_ptr<CachedFrame>> frame_cache_;  // by stream id
  std::map<std::string, std::pair<uint64_t, std::shared_ptr<const std::string>>> level_cache_;
};

}  // namespace footfall::observe

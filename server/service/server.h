// Server: wires the level store, the worker pool and both services into one gRPC server with
// grpc.health.v1 and server reflection, behind the door of SecurityOptions (TLS, tokens). main.cc
// and the service tests both use it, so tests exercise exactly what the binary runs.
#pragma once

#include <grpcpp/grpcpp.h>

#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "server/core/settings.h"
#include "server/core/status.h"
#include "server/level/embree_device.h"
#include "server/level/level_store.h"
#include "server/service/frame_feed.h"
#include "server/service/level_service.h"
#include "server/service/limits.h"
#include "server/service/placement_service.h"
#include "server/service/security_options.h"
#include "server/service/service_metrics.h"
#include "server/service/token_auth.h"
#include "server/service/worker_pool.h"

namespace footfall::service {

struct ServerOptions {
  std::string listen = "127.0.0.1:50051";  // host:port (port 0 = pick one) or unix:/path
  std::filesystem::path asset_root = ".";  // LoadLevel paths are relative to it
  // Loaded before the port opens: (level id, path relative to asset_root).
  std::vector<std::pair<std::string, std::string>> startup_levels;
  bool demo_level = true;  // serve the embedded demo level as "demo"
  size_t threads = 0;      // worker threads for large frames; 0 = hardware concurrency
  Limits limits;
  SecurityOptions security;
  core::SolverSettings defaults;
  // Observability (server/observe exports them): record ServiceMetrics and install the gRPC
  // metrics interceptor; keep a FrameFeed of the streams for the live viewer. Off: nothing is
  // recorded or copied on the per-frame path.
  bool record_metrics = false;
  bool frame_feed = false;
};

class Server {
 public:
  // Loads the startup levels, opens the port, reports SERVING. Errors: a startup level that
  // does not load (its status), a port that cannot be bound (UNAVAILABLE), security options
  // that do not hold together or files they name that cannot be read (INVALID_ARGUMENT, see
  // transport_security.h and token_auth.h). Turns abseil's Mutex
  // deadlock detection off for the process: a debugging aid that Debian's abseil leaves on and
  // gRPC pays for on every lock (2 to 4% of server CPU under load, docs/PERFORMANCE.md).
  static core::StatusOr<std::unique_ptr<Server>> Start(const ServerOptions& options);
  ~Server();

  // "127.0.0.1:43121" (the selected port) or "unix:/path".
  const std::string& address() const { return address_; }
  int port() const { return port_; }

  // Health NOT_SERVING, streams finished with UNAVAILABLE, open uploads cancelled (nothing of
  // them committed), then the server stops: streams, uploads and loads in flight get at most
  // `grace` to end, other calls 250 ms more; idle connections are not waited for. Idempotent.
  void Shutdown(std::chrono::milliseconds grace = std::chrono::milliseconds(2000));
  // Blocks until Shutdown has been called and the server has stopped.
  void Wait();

  // Reads the token files again (SIGHUP): new tokens are accepted and removed ones refused from
  // the next call on; on an error the previous tokens stay. kInvalidArgument when token auth is
  // off or a file does not read (the message names the file and line, never a token).
  core::Status ReloadTokens();
  bool token_auth() const { return auth_ != nullptr; }
  // (full-access, read-only) tokens in force; (0, 0) when token auth is off.
  std::pair<size_t, size_t> token_counts() const {
    if (!auth_) return {0, 0};
    return {auth_->full_access_count(), auth_->read_only_count()};
  }

  level::LevelStore& levels() { return *store_; }
  const PlacementStats& placement_stats() const { return placement_->stats(); }
  const LevelStats& level_stats() const { return level_service_->stats(); }
  // Null unless ServerOptions::record_metrics / frame_feed.
  const ServiceMetrics* metrics() const { return metrics_.get(); }
  FrameFeed* feed() const { return feed_.get(); }

 private:
  Server() = default;
  std::unique_ptr<level::EmbreeDevice> device_;
  std::unique_ptr<level::LevelStore> store_;
  std::unique_ptr<WorkerPool> pool_;
  std::unique_ptr<LevelService> level_service_;
  std::unique_ptr<PlacementService> placement_;
  std::unique_ptr<ServiceMetrics> metrics_;
  std::unique_ptr<FrameFeed> feed_;
  std::shared_ptr<TokenAuth> auth_;  // null when no token file is given
  std::unique_ptr<grpc::Server> server_;
  std::string address_;
  int port_ = 0;
  std::once_flag shutdown_once_;
};

}  // namespace footfall::service

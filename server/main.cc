// footfall-server: flags, wiring, signals. Nothing else.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "server/observe/metrics_endpoint.h"
#include "server/observe/viewer_server.h"
#include "server/service/server.h"

int main(int argc, char** argv) {
  footfall::service::ServerOptions options;
  std::vector<std::string> levels;
  bool no_demo = false;
  std::string log_level = "info";
  footfall::service::Limits& limits = options.limits;
  footfall::service::SecurityOptions& security = options.security;
  bool no_reflection = false;
  std::string metrics_address;
  footfall::observe::ViewerOptions viewer_options;
  viewer_options.address.clear();

  CLI::App app{"footfall-server: foot placement as a service (gRPC, Embree)"};
  app.add_option("--listen", options.listen, "host:port (port 0 picks one) or unix:/path")
      ->capture_default_str();
  app.add_option("--asset-root", options.asset_root, "LoadLevel paths are relative to this folder")
      ->capture_default_str();
  app.add_option("--level", levels, "ID=PATH, loaded at startup (PATH relative to --asset-root)");
  app.add_option("--threads", options.threads, "worker threads for large frames (0 = all cores)")
      ->capture_default_str();
  app.add_flag("--no-demo", no_demo, "do not serve the embedded demo level as 'demo'");
  app.add_option("--max-characters", limits.max_characters_per_frame, "characters per frame")
      ->capture_default_str();
  app.add_option("--max-feet", limits.max_feet_per_character, "feet per character")
      ->capture_default_str();
  app.add_option("--max-levels", limits.max_levels, "levels held at once")->capture_default_str();
  app.add_option("--max-triangles", limits.max_triangles, "triangles per level")
      ->capture_default_str();
  app.add_option("--max-upload-bytes", limits.max_upload_bytes, "bytes per level file or upload")
      ->capture_default_str();
  app.add_option("--max-message-bytes", limits.max_message_bytes, "bytes per gRPC message")
      ->capture_default_str();
  app.add_option("--max-streams", limits.max_streams, "StreamCorrections streams open at once")
      ->capture_default_str();
  app.add_option("--max-streams-per-connection", limits.max_streams_per_connection,
                 "StreamCorrections streams open at once on one connection")
      ->capture_default_str();
  app.add_option("--max-concurrent-uploads", limits.max_concurrent_uploads,
                 "UploadLevel calls in progress at once")
      ->capture_default_str();
  app.add_option("--max-concurrent-loads", limits.max_concurrent_loads,
                 "LoadLevel calls in progress at once")
      ->capture_default_str();
  app.add_option("--upload-max-open-s", limits.upload_max_open_s,
                 "an upload still sending after this long is ended (seconds)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--upload-max-idle-s", limits.upload_max_idle_s,
                 "an upload that sends nothing for this long is ended (seconds)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--max-level-bytes", limits.max_level_bytes,
                 "memory of all levels held together (LevelInfo.memory_bytes summed, bytes)")
      ->capture_default_str();
  app.add_option("--character-idle-s", limits.character_idle_s,
                 "stream: forget characters absent this long (seconds)")
      ->capture_default_str();
  app.add_option("--tls-cert", security.tls_cert_file, "PEM certificate chain: serve TLS");
  app.add_option("--tls-key", security.tls_key_file, "PEM private key of --tls-cert");
  app.add_option("--tls-client-ca", security.tls_client_ca_file,
                 "PEM CA: require and verify client certificates (mutual TLS)");
  app.add_flag("--insecure", security.insecure,
               "allow plaintext on a non-loopback address (logs a warning)");
  app.add_option("--auth-token-file", security.auth_token_file,
                 "bearer tokens, one per line (# comments): every call but health needs one; "
                 "reloaded on SIGHUP");
  app.add_option("--read-only-token-file", security.read_only_token_file,
                 "bearer tokens that may stream, correct and raycast, not load/upload/unload");
  app.add_flag("--no-reflection", no_reflection, "do not serve grpc.reflection");
  app.add_option("--metrics", metrics_address,
                 "serve Prometheus metrics at http://ADDR/metrics (host:port, port 0 picks one; "
                 "a bare PORT is loopback)");
  app.add_option("--viewer", viewer_options.address,
                 "serve the live viewer at http://ADDR/ (host:port, port 0 picks one; a bare PORT "
                 "is loopback)");
  app.add_option("--viewer-three-dir", viewer_options.three_dir,
                 "folder of three.min.js and examples/js/controls/OrbitControls.js")
      ->capture_default_str();
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::from_str(log_level));

  for (const std::string& level : levels) {
    const size_t eq = level.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == level.size()) {
      std::fprintf(stderr, "--level %s: expected ID=PATH\n", level.c_str());
      return 2;
    }
    options.startup_levels.emplace_back(level.substr(0, eq), level.substr(eq + 1));
  }
  options.demo_level = !no_demo;
  security.reflection = !no_reflection;
  options.record_metrics = !metrics_address.empty();
  options.frame_feed = !viewer_options.address.empty();

  // Signals are taken by sigwait below; block them before any thread starts so that every
  // thread inherits the mask.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  auto server = footfall::service::Server::Start(options);
  if (!server.ok()) {
    spdlog::error("cannot start: {}", server.status().message());
    return 1;
  }
  const std::string& address = (*server)->address();
  std::printf("footfall-server listening on %s\n", address.c_str());
  for (const auto& info : (*server)->levels().List()) {
    std::printf("  level '%s' v%llu: %llu triangles\n", info.level_id.c_str(),
                static_cast<unsigned long long>(info.version),
                static_cast<unsigned long long>(info.triangle_count));
  }
  std::unique_ptr<footfall::observe::MetricsEndpoint> metrics;
  if (!metrics_address.empty()) {
    auto started = footfall::observe::MetricsEndpoint::Start(metrics_address, server->get());
    if (!started.ok()) {
      spdlog::error("cannot start: {}", started.status().message());
      return 1;
    }
    metrics = std::move(*started);
    std::printf("metrics on http://%s/metrics\n", metrics->address().c_str());
  }
  std::unique_ptr<footfall::observe::ViewerServer> viewer;
  if (!viewer_options.address.empty()) {
    auto started = footfall::observe::ViewerServer::Start(viewer_options, server->get());
    if (!started.ok()) {
      spdlog::error("cannot start: {}", started.status().message());
      return 1;
    }
    viewer = std::move(*started);
    std::printf("viewer on http://%s/\n", viewer->address().c_str());
  }
  std::printf("try: build/bin/footfall-cli --server %s raycast demo 0 2 0\n", address.c_str());
  std::fflush(stdout);

  int signal = 0;
  while (sigwait(&signals, &signal) == 0 && signal == SIGHUP) {
    if (!(*server)->token_auth()) {
      spdlog::info("SIGHUP: no token files to reload");
      continue;
    }
    const auto reloaded = (*server)->ReloadTokens();
    if (reloaded.ok()) {
      spdlog::info("SIGHUP: token files reloaded: {} full-access and {} read-only tokens",
                   (*server)->token_counts().first, (*server)->token_counts().second);
    } else {
      spdlog::error("SIGHUP: token files not reloaded, the previous tokens stay: {}",
                    reloaded.message());
    }
  }
  spdlog::info("signal {}: NOT_SERVING, finishing streams, stopping", signal);
  viewer.reset();
  metrics.reset();
  (*server)->Shutdown();
  (*server)->Wait();
  spdlog::info("stopped");
  return 0;
}

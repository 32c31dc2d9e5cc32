// footfall::Client: one connection (a gRPC channel) to a footfall server, with the level calls
// (load, upload, list, unload, raycast) and the factory of Sessions (the per-frame stream).
//
//   auto client = footfall::Client::Connect("127.0.0.1:50051");
//   if (!client.ok()) { log(client.status().ToString()); return; }
//   auto session = (*client)->OpenSession({.level_id = "demo"});
//
// Over TLS with a client certificate and a token (see the server's --tls-* flags):
//   footfall::ClientOptions options;
//   options.tls_root_certs_pem = ReadFile("ca.pem");
//   options.tls_client_cert_pem = ReadFile("client.pem");
//   options.tls_client_key_pem = ReadFile("client.key");
//   options.auth_token = "s3cret";
//   auto client = footfall::Client::Connect("footfall.internal:50051", options);
//
// Deadlines: every call has one (ClientOptions::call_timeout, or level_timeout for LoadLevel
// and UploadLevel, or the call's own `timeout`); no call waits longer. Errors come back as a
// Status (status.h), never as an exception.
//
// Thread-safety: every method may be called from any thread, concurrently (calls do not share
// state beyond the channel, which gRPC makes thread-safe).
// Lifetime: a Session keeps its own reference to the channel, so it may outlive the Client;
// destroying the Client cancels no Session.
#pragma once

#include <chrono>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "footfall/engine_frame.h"
#include "footfall/export.h"
#include "footfall/session.h"
#include "footfall/status.h"
#include "footfall/types.h"

namespace footfall {

namespace client {
struct ClientCore;  // the channel and stubs (client/src/client_core.h)
}  // namespace client

struct ClientOptions {
  // Connect waits this long for the server to accept the connection; 0 = do not wait.
  std::chrono::milliseconds connect_timeout{2000};
  // Connect fails with kUnavailable when the server is not reachable within connect_timeout.
  // false: Connect always succeeds and the channel (and any Session) keeps trying in the
  // background: what an engine wants when the sidecar may start after it.
  bool require_connection = true;
  // Deadline of ListLevels, UnloadLevel and Raycast when the call gives none.
  std::chrono::milliseconds call_timeout{5000};
  // Deadline of LoadLevel and UploadLevel when the call gives none (building a large level takes
  // seconds).
  std::chrono::milliseconds level_timeout{60000};
  // UploadLevel splits meshes into self-contained chunks of about this many bytes [1 KiB, 64 MiB].
  size_t upload_chunk_bytes = 1u << 20;
  // Largest message the client sends or accepts, bytes (the server has its own limit).
  int max_message_bytes = 64 << 20;
  // The channel's own connection backoff between attempts to reach the server (gRPC defaults to
  // 1 s growing to 120 s, far too slow for a sidecar that restarts).
  std::chrono::milliseconds reconnect_min{100};
  std::chrono::milliseconds reconnect_max{2000};

  // Transport security: TLS when `tls` is true or any PEM below is given, else plaintext.
  bool tls = false;
  // PEM root certificates that verify the server's certificate; empty = gRPC's default roots.
  std::string tls_root_certs_pem;
  // PEM certificate chain and private key this client presents (mutual TLS): both or neither.
  std::string tls_client_cert_pem;
  std::string tls_client_key_pem;
  // The name the server's certificate must carry when it is not the host of the address (e.g.
  // an IP address and a certificate for "footfall.internal"); empty = the address's host.
  std::string tls_server_name;
  // Sent as `authorization: Bearer TOKEN` on every call and stream; empty = none. Visible ASCII
  // (0x21 to 0x7E). The server refuses calls without a token it accepts with kUnauthenticated,
  // and level changes with a read-only token with kPermissionDenied.
  std::string auth_token;
};

class FOOTFALL_API Client {
 public:
  // `address`: "host:port" (TCP) or "unix:/path". Errors: kInvalidArgument for an empty address
  // or bad options; kUnavailable when require_connection and the server is not reachable within
  // connect_timeout.
  static Result<std::unique_ptr<Client>> Connect(const std::string& address,
                                                 const ClientOptions& options = {});
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  const std::string& address() const;
  // Whether the channel is connected now (never waits).
  bool connected() const;

  // Loads a level file from the server's asset root (kNotFound, kPermissionDenied,
  // kInvalidArgument naming file and line, ...). A failed load leaves the previous version.
  Result<LevelInfo> LoadLevel(const LoadLevelRequest& request,
                              std::optional<std::chrono::milliseconds> timeout = std::nullopt);
  // Sends a collision mesh given in `frame` (converted to canonical here: positions scaled and
  // mirrored, winding kept counter-clockwise from the front). Meshes are split into chunks of
  // about ClientOptions::upload_chunk_bytes, each self-contained. kInvalidArgument when a mesh
  // is malformed ("meshes[2].indices[9] is 40 (beyond 12 vertices)"), before anything is sent.
  Result<LevelInfo> UploadLevel(const UploadLevelRequest& request,
                                EngineFrame frame = EngineFrame::kCanonical,
                                std::optional<std::chrono::milliseconds> timeout = std::nullopt);
  Result<std::vector<LevelInfo>> ListLevels(
      std::optional<std::chrono::milliseconds> timeout = std::nullopt);
  Status UnloadLevel(const std::string& level_id,
                     std::optional<std::chrono::milliseconds> timeout = std::nullopt);
  // Rays and hits in `frame` (max_distance_m and distance_m in its length unit).
  Result<RaycastResult> Raycast(const std::string& level_id, const std::vector<Ray>& rays,
                                EngineFrame frame = EngineFrame::kCanonical,
                                std::optional<std::chrono::milliseconds> timeout = std::nullopt);

  // Opens a StreamCorrections session. The stream is started at once and reconnected in the
  // background; this never waits for the server. kInvalidArgument for bad options.
  Result<std::unique_ptr<Session>> OpenSession(const SessionOptions& options = {});

 private:
  explicit Client(std::shared_ptr<client::ClientCore> core);
  std::shared_ptr<client::ClientCore> core_;
};

}  // namespace footfall

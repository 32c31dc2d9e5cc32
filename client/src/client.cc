#include "footfall/client.h"

#include <fmt/format.h>

#include <algorithm>
#include <limits>

#include "client/src/client_core.h"
#include "client/src/proto_convert.h"
#include "client/src/session_core.h"

namespace footfall {
namespace {

namespace pb = ::footfall::v1;
using client::FromGrpc;

constexpr size_t kMinChunkBytes = 1u << 10;
constexpr size_t kMaxChunkBytes = 64u << 20;
// Worst case per triangle in a chunk: three indices and three fresh vertices.
constexpr size_t kBytesPerTriangle = 3 * sizeof(uint32_t) + 9 * sizeof(float);

void SetDeadline(grpc::ClientContext* context, std::chrono::milliseconds timeout) {
  context->set_deadline(std::chrono::system_clock::now() + timeout);
}

Status Invalid(std::string message) { return {StatusCode::kInvalidArgument, std::move(message)}; }

}  // namespace

const char* StatusCodeName(StatusCode code) {
  switch (code) {
    case StatusCode::kOk:
      return "OK";
    case StatusCode::kCancelled:
      return "CANCELLED";
    case StatusCode::kUnknown:
      return "UNKNOWN";
    case StatusCode::kInvalidArgument:
      return "INVALID_ARGUMENT";
    case StatusCode::kDeadlineExceeded:
      return "DEADLINE_EXCEEDED";
    case StatusCode::kNotFound:
      return "NOT_FOUND";
    case StatusCode::kAlreadyExists:
      return "ALREADY_EXISTS";
    case StatusCode::kPermissionDenied:
      return "PERMISSION_DENIED";
    case StatusCode::kResourceExhausted:
      return "RESOURCE_EXHAUSTED";
    case StatusCode::kFailedPrecondition:
      return "FAILED_PRECONDITION";
    case StatusCode::kAborted:
      return "ABORTED";
    case StatusCode::kOutOfRange:
      return "OUT_OF_RANGE";
    case StatusCode::kUnimplemented:
      return "UNIMPLEMENTED";
    case StatusCode::kInternal:
      return "INTERNAL";
    case StatusCode::kUnavailable:
      return "UNAVAILABLE";
    case StatusCode::kDataLoss:
      return "DATA_LOSS";
    case StatusCode::kUnauthenticated:
      return "UNAUTHENTICATED";
  }
  return "UNKNOWN";
}

Result<std::unique_ptr<Client>> Client::Connect(const std::string& address,
                                                const ClientOptions& options) {
  if (address.empty()) return Invalid("address is empty (expected host:port or unix:/path)");
  if (options.connect_timeout.count() < 0 || options.call_timeout.count() <= 0 ||
      options.level_timeout.count() <= 0) {
    return Invalid("timeouts must be positive (connect_timeout may be 0)");
  }
  if (options.upload_chunk_bytes < kMinChunkBytes || options.upload_chunk_bytes > kMaxChunkBytes) {
    return Invalid(fmt::format("upload_chunk_bytes is {} (must be within [{}, {}])",
                               options.upload_chunk_bytes, kMinChunkBytes, kMaxChunkBytes));
  }
  if (options.reconnect_min.count() <= 0 || options.reconnect_max < options.reconnect_min) {
    return Invalid("reconnect_min must be positive and at most reconnect_max");
  }
  for (size_t i = 0; i < options.auth_token.size(); ++i) {
    const auto c = static_cast<unsigned char>(options.auth_token[i]);
    if (c < 0x21 || c > 0x7E) {
      return Invalid(fmt::format(
          "auth_token character {} is 0x{:02X} (a token is visible ASCII, 0x21 to 0x7E)", i + 1,
          c));
    }
  }
  const bool tls = options.tls || !options.tls_root_certs_pem.empty() ||
                   !options.tls_client_cert_pem.empty() || !options.tls_client_key_pem.empty();
  if (options.tls_client_cert_pem.empty() != options.tls_client_key_pem.empty()) {
    return Invalid("tls_client_cert_pem and tls_client_key_pem go together (both or neither)");
  }
  auto core = std::make_shared<client::ClientCore>();
  core->address = address;
  core->options = options;
  core->bearer = "Bearer " + options.auth_token;
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(options.max_message_bytes);
  args.SetMaxSendMessageSize(options.max_message_bytes);
  const int min_ms = static_cast<int>(options.reconnect_min.count());
  const int max_ms = static_cast<int>(options.reconnect_max.count());
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, min_ms);
  args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, min_ms);
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, max_ms);
  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
  if (tls) {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = options.tls_root_certs_pem;  // empty: gRPC's default roots
    ssl.pem_cert_chain = options.tls_client_cert_pem;
    ssl.pem_private_key = options.tls_client_key_pem;
    credentials = grpc::SslCredentials(ssl);
    if (!options.tls_server_name.empty()) {
      args.SetSslTargetNameOverride(options.tls_server_name);
    }
  }
  core->channel = grpc::CreateCustomChannel(address, credentials, args);
  core->levels = pb::LevelService::NewStub(core->channel);
  core->placement = pb::FootPlacementService::NewStub(core->channel);
  if (options.connect_timeout.count() > 0) {
    const bool connected =
        core->channel->WaitForConnected(std::chrono::system_clock::now() + options.connect_timeout);
    if (!connected && options.require_connection) {
      return Status(StatusCode::kUnavailable,
                    fmt::format("no footfall server at {} within {} ms{}", address,
                                options.connect_timeout.count(),
                                tls ? " (over TLS: or the server's certificate is not signed by "
                                      "tls_root_certs_pem, does not name the host, or the server "
                                      "refused this client's certificate)"
                                    : ""));
    }
  }
  return std::unique_ptr<Client>(new Client(std::move(core)));
}

Client::Client(std::shared_ptr<client::ClientCore> core) : core_(std::move(core)) {}
Client::~Client() = default;

const std::string& Client::address() const { return core_->address; }

bool Client::connected() const { return core_->channel->GetState(false) == GRPC_CHANNEL_READY; }

Result<LevelInfo> Client::LoadLevel(const LoadLevelRequest& request,
                                    std::optional<std::chrono::milliseconds> timeout) {
  grpc::ClientContext context;
  core_->Authorize(&context);
  SetDeadline(&context, timeout.value_or(core_->options.level_timeout));
  pb::LoadLevelRequest proto;
  client::ToProto(request, &proto);
  pb::LevelInfo answer;
  if (Status s = FromGrpc(core_->levels->LoadLevel(&context, proto, &answer)); !s.ok()) return s;
  LevelInfo info;
  client::FromProto(answer, &info);
  return info;
}

Result<LevelInfo> Client::UploadLevel(const UploadLevelRequest& request, EngineFrame frame,
                                      std::optional<std::chrono::milliseconds> timeout) {
  if (request.level_id.empty()) return Invalid("level_id is empty");
  uint64_t triangles = 0;
  size_t max_vertices = 0;
  for (size_t i = 0; i < request.meshes.size(); ++i) {
    if (Status s = client::ValidateMesh(request.meshes[i], i); !s.ok()) return s;
    triangles += request.meshes[i].indices.size() / 3;
    max_vertices = std::max(max_vertices, request.meshes[i].positions.size() / 3);
  }
  grpc::ClientContext context;
  core_->Authorize(&context);
  SetDeadline(&context, timeout.value_or(core_->options.level_timeout));
  pb::LevelInfo answer;
  std::unique_ptr<grpc::ClientWriter<pb::UploadLevelChunk>> writer =
      core_->levels->UploadLevel(&context, &answer);
  pb::UploadLevelChunk chunk;
  pb::UploadLevelHeader* header = chunk.mutable_header();
  header->set_level_id(request.level_id);
  header->set_expected_triangle_count(triangles);
  client::ToProto(request.layer_rules, header->mutable_layer_rules());
  bool open = writer->Write(chunk);
  const size_t per_chunk =
      std::max<size_t>(1, core_->options.upload_chunk_bytes / kBytesPerTriangle);
  std::vector<uint32_t> remap(max_vertices, std::numeric_limits<uint32_t>::max());
  for (const Mesh& mesh : request.meshes) {
    const size_t mesh_triangles = mesh.indices.size() / 3;
    for (size_t first = 0; open && first < mesh_triangles; first += per_chunk) {
      const size_t count = std::min(per_chunk, mesh_triangles - first);
      client::EncodeMeshChunk(mesh, first, count, frame, &remap, chunk.mutable_mesh());
      open = writer->Write(chunk);
    }
    if (!open) break;  // the server ended the call early: Finish() says why
  }
  if (open) writer->WritesDone();
  if (Status s = FromGrpc(writer->Finish()); !s.ok()) return s;
  LevelInfo info;
  client::FromProto(answer, &info);
  return info;
}

Result<std::vector<LevelInfo>> Client::ListLevels(
    std::optional<std::chrono::milliseconds> timeout) {
  grpc::ClientContext context;
  core_->Authorize(&context);
  SetDeadline(&context, timeout.value_or(core_->options.call_timeout));
  pb::ListLevelsResponse answer;
  if (Status s = FromGrpc(core_->levels->ListLevels(&context, {}, &answer)); !s.ok()) return s;
  std::vector<LevelInfo> levels(static_cast<size_t>(answer.levels_size()));
  for (int i = 0; i < answer.levels_size(); ++i) client::FromProto(answer.levels(i), &levels[i]);
  return levels;
}

Status Client::UnloadLevel(const std::string& level_id,
                           std::optional<std::chrono::milliseconds> timeout) {
  grpc::ClientContext context;
  core_->Authorize(&context);
  SetDeadline(&context, timeout.value_or(core_->options.call_timeout));
  pb::UnloadLevelRequest request;
  request.set_level_id(level_id);
  pb::UnloadLevelResponse answer;
  return FromGrpc(core_->levels->UnloadLevel(&context, request, &answer));
}

Result<RaycastResult> Client::Raycast(const std::string& level_id, const std::vector<Ray>& rays,
                                      EngineFrame frame,
                                      std::optional<std::chrono::milliseconds> timeout) {
  grpc::ClientContext context;
  core_->Authorize(&context);
  SetDeadline(&context, timeout.value_or(core_->options.call_timeout));
  pb::RaycastRequest request;
  request.set_level_id(level_id);
  for (const Ray& ray : rays) client::ToProto(ray, frame, request.add_rays());
  pb::RaycastResponse answer;
  if (Status s = FromGrpc(core_->levels->Raycast(&context, request, &answer)); !s.ok()) return s;
  RaycastResult result;
  result.level_version = answer.level_version();
  result.hits.resize(static_cast<size_t>(answer.hits_size()));
  for (int i = 0; i < answer.hits_size(); ++i) {
    client::FromProto(answer.hits(i), frame, &result.hits[i]);
  }
  return result;
}

Result<std::unique_ptr<Session>> Client::OpenSession(const SessionOptions& options) {
  if (options.reconnect_min.count() <= 0 || options.reconnect_max < options.reconnect_min) {
    return Invalid("reconnect_min must be positive and at most reconnect_max");
  }
  if (options.fade_time.count() < 0 || options.stale_after.count() < 0 ||
      options.stall_timeout.count() < 0) {
    return Invalid("fade_time, stale_after and stall_timeout may not be negative");
  }
  if (options.rtt_window < 16 || options.rtt_window > 65536) {
    return Invalid(
        fmt::format("rtt_window is {} (must be within [16, 65536])", options.rtt_window));
  }
  auto core = std::make_shared<client::SessionCore>(core_, options);
  core->Start();
  return std::unique_ptr<Session>(new Session(std::move(core)));
}

}  // namespace footfall

#include "server/service/server.h"

#include <absl/synchronization/mutex.h>
#include <fmt/format.h>
#include <google/protobuf/descriptor.h>
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/impl/server_builder_option.h>
#include <grpcpp/impl/server_builder_plugin.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <thread>
#include <vector>

#include "server/level/demo_level.h"
#include "server/level/level_file.h"
#include "server/service/transport_security.h"

namespace footfall::service {
namespace {

// What unary calls still in flight get once the long calls have ended at shutdown.
constexpr std::chrono::milliseconds kShortCallGrace(250);

constexpr const char* kServiceNames[] = {"", "footfall.v1.LevelService",
                                         "footfall.v1.FootPlacementService"};

// Removes the reflection plugin that InitProtoReflectionServerBuilderPlugin registers for every
// ServerBuilder of the process (--no-reflection).
class WithoutReflection : public grpc::ServerBuilderOption {
 public:
  void UpdateArguments(grpc::ChannelArguments*) override {}
  void UpdatePlugins(std::vector<std::unique_ptr<grpc::ServerBuilderPlugin>>* plugins) override {
    std::erase_if(*plugins, [](const std::unique_ptr<grpc::ServerBuilderPlugin>& plugin) {
      return plugin->name() == "proto_server_reflection";
    });
  }
};

void SetServing(grpc::Server* server, bool serving) {
  grpc::HealthCheckServiceInterface* health = server->GetHealthCheckService();
  if (health == nullptr) return;
  for (const char* name : kServiceNames) health->SetServingStatus(name, serving);
}

// Creates the counters of footfall's own methods (from the services' descriptors) before the
// server starts, so that their calls find them without a lock.
void PrimeMethods(GrpcMetrics* grpc) {
  const google::protobuf::DescriptorPool* pool = google::protobuf::DescriptorPool::generated_pool();
  for (const char* name : kServiceNames) {
    const google::protobuf::ServiceDescriptor* service =
        *name != '\0' ? pool->FindServiceByName(name) : nullptr;
    if (service == nullptr) continue;
    for (int i = 0; i < service->method_count(); ++i) {
      const google::protobuf::MethodDescriptor* method = service->method(i);
      grpc->Prime(fmt::format("/{}/{}", service->full_name(), method->name()),
                  RpcTypeName(method->client_streaming(), method->server_streaming()));
    }
  }
}

}  // namespace

core::StatusOr<std::unique_ptr<Server>> Server::Start(const ServerOptions& options) {
  absl::SetMutexDeadlockDetectionMode(absl::OnDeadlockCycle::kIgnore);
  std::unique_ptr<Server> s(new Server());
  // The door first: a server whose security options are wrong loads no level.
  const SecurityOptions& security = options.security;
  std::shared_ptr<grpc::AuthMetadataProcessor> processor;
  if (!security.auth_token_file.empty() || !security.read_only_token_file.empty()) {
    auto auth = TokenAuth::Create(security.auth_token_file, security.read_only_token_file);
    if (!auth.ok()) return auth.status();
    s->auth_ = std::move(*auth);
    processor = std::make_shared<TokenAuthProcessor>(s->auth_);
    spdlog::info("token auth on: {} full-access and {} read-only tokens",
                 s->auth_->full_access_count(), s->auth_->read_only_count());
  }
  auto credentials = MakeServerCredentials(security, options.listen, std::move(processor));
  if (!credentials.ok()) return credentials.status();
  s->device_ = std::make_unique<level::EmbreeDevice>();
  s->store_ = std::make_unique<level::LevelStore>(*s->device_, options.limits.max_levels,
                                                  options.limits.max_level_bytes);
  const size_t threads =
      options.threads > 0 ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  s->pool_ = std::make_unique<WorkerPool>(threads);

  if (options.demo_level) {
    auto info = s->store_->Commit("demo", level::BuildDemoLevel(), {}, "embedded demo level");
    if (!info.ok()) return info.status();
  }
  level::LoadLimits load_limits;
  load_limits.max_file_bytes = options.limits.max_upload_bytes;
  load_limits.max_triangles = options.limits.max_triangles;
  for (const auto& [id, relative] : options.startup_levels) {
    auto path = level::ResolveAssetPath(options.asset_root, relative);
    if (!path.ok()) return path.status();
    const auto start = std::chrono::steady_clock::now();
    auto mesh = level::LoadLevelFile(*path, relative, load_limits);
    if (!mesh.ok()) return mesh.status();
    const double parse_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    auto info = s->store_->Commit(id, *mesh, {}, relative, parse_ms);
    if (!info.ok()) return info.status();
    spdlog::info("level {} loaded from {}: {} triangles in {:.1f} ms", id, relative,
                 info->triangle_count, info->build_ms);
  }

  s->level_service_ =
      std::make_unique<LevelService>(s->store_.get(), options.asset_root, options.limits);
  s->placement_ = std::make_unique<PlacementService>(s->store_.get(), s->pool_.get(),
                                                     options.defaults, options.limits);
  if (options.record_metrics) {
    s->metrics_ = std::make_unique<ServiceMetrics>();
    PrimeMethods(&s->metrics_->grpc);
  }
  if (options.frame_feed) s->feed_ = std::make_unique<FrameFeed>();
  s->placement_->Observe(s->metrics_.get(), s->feed_.get());

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int selected_port = 0;
  if (!security.reflection) builder.SetOption(std::make_unique<WithoutReflection>());
  builder.AddListeningPort(options.listen, *credentials, &selected_port);
  builder.SetMaxReceiveMessageSize(options.limits.max_message_bytes);
  builder.SetMaxSendMessageSize(options.limits.max_message_bytes);
  if (s->metrics_) {
    std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> creators;
    creators.push_back(std::make_unique<MetricsInterceptorFactory>(s->metrics_.get()));
    builder.experimental().SetInterceptorCreators(std::move(creators));
  }
  builder.RegisterService(s->level_service_.get());
  builder.RegisterService(s->placement_.get());
  s->server_ = builder.BuildAndStart();
  const bool is_unix = options.listen.rfind("unix:", 0) == 0;
  if (!s->server_ || (!is_unix && selected_port == 0)) {
    return core::Status(core::StatusCode::kUnavailable,
                        fmt::format("cannot listen on {}", options.listen));
  }
  s->port_ = selected_port;
  if (is_unix) {
    s->address_ = options.listen;
  } else {
    const std::string host = options.listen.substr(0, options.listen.rfind(':'));
    s->address_ = fmt::format("{}:{}", host, selected_port);
  }
  SetServing(s->server_.get(), true);
  return s;
}

Server::~Server() { Shutdown(); }

core::Status Server::ReloadTokens() {
  if (!auth_) {
    return core::Status(core::StatusCode::kInvalidArgument,
                        "token auth is off (no --auth-token-file or --read-only-token-file)");
  }
  return auth_->Reload();
}

void Server::Shutdown(std::chrono::milliseconds grace) {
  std::call_once(shutdown_once_, [&] {
    if (!server_) return;
    SetServing(server_.get(), false);
    placement_->BeginShutdown();
    level_service_->BeginShutdown();
    // The long calls (streams, uploads, loads) get up to `grace` to end; then the short ones
    // still in flight get kShortCallGrace. gRPC would otherwise also wait, up to the deadline,
    // for every client to close its connection, and a hung client (or one that holds a call the
    // server cancelled) never does.
    const auto deadline = std::chrono::steady_clock::now() + grace;
    const auto long_calls_open = [&] {
      return placement_stats().active_streams.load() > 0 ||
             level_stats().active_uploads.load() > 0 || level_stats().active_loads.load() > 0;
    };
    while (long_calls_open() && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    const auto left = std::max(std::chrono::steady_clock::duration::zero(),
                               deadline - std::chrono::steady_clock::now());
    server_->Shutdown(std::chrono::system_clock::now() +
                      std::min<std::chrono::steady_clock::duration>(left, kShortCallGrace));
  });
}

void Server::Wait() {
  if (server_) server_->Wait();
}

}  // namespace footfall::service

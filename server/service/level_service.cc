#include "server/service/level_service.h"

#include <fmt/format.h>
#include <grpc/grpc.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>

#include "server/level/quote_input.h"
#include "server/service/proto_convert.h"
#include "server/service/status_map.h"

namespace footfall::service {
namespace {

double MillisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

grpc::Status CheckLevelId(const std::string& id) {
  if (id.empty()) return {grpc::StatusCode::INVALID_ARGUMENT, "level_id is empty"};
  if (id.size() > 256) return {grpc::StatusCode::INVALID_ARGUMENT, "level_id is over 256 bytes"};
  return grpc::Status::OK;
}

// Seconds as a steady_clock duration, capped at about 30 years (no overflow for huge flags).
std::chrono::steady_clock::duration SecondsToDuration(double seconds) {
  const double capped = std::clamp(seconds, 0.0, 1.0e9);
  return std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(capped));
}

}  // namespace

LevelService::LevelService(level::LevelStore* store, std::filesystem::path asset_root,
                           const Limits& limits)
    : store_(store),
      asset_root_(std::move(asset_root)),
      limits_(limits),
      upload_max_open_(SecondsToDuration(limits.upload_max_open_s)),
      upload_max_idle_(SecondsToDuration(limits.upload_max_idle_s)) {
  load_limits_.max_file_bytes = limits.max_upload_bytes;
  load_limits_.max_triangles = limits.max_triangles;
  watchdog_ = std::thread([this] { RunWatchdog(); });
}

LevelService::~LevelService() {
  {
    std::lock_guard lock(uploads_mutex_);
    stopping_ = true;
  }
  watchdog_wake_.notify_all();
  watchdog_.join();
}

grpc::Status LevelService::LoadLevel(grpc::ServerContext*, const pb::LoadLevelRequest* request,
                                     pb::LevelInfo* response) {
  {
    std::lock_guard lock(uploads_mutex_);
    if (loads_in_progress_ >= limits_.max_concurrent_loads) {
      return {grpc::StatusCode::RESOURCE_EXHAUSTED,
              fmt::format("max_concurrent_loads {} reached: that many LoadLevel calls are in "
                          "progress on this server; try again when one has ended",
                          limits_.max_concurrent_loads)};
    }
    ++loads_in_progress_;
  }
  stats_.active_loads.fetch_add(1, std::memory_order_relaxed);
  struct LoadScope {
    LevelService* service;
    ~LoadScope() {
      service->stats_.active_loads.fetch_sub(1, std::memory_order_relaxed);
      std::lock_guard lock(service->uploads_mutex_);
      --service->loads_in_progress_;
    }
  } scope{this};
  if (grpc::Status s = CheckLevelId(request->level_id()); !s.ok()) return s;
  auto rules = FromProto(request->layer_rules());
  if (!rules.ok()) return ToGrpcStatus(rules.status());
  auto path = level::ResolveAssetPath(asset_root_, request->path());
  if (!path.ok()) return ToGrpcStatus(path.status());
  // Messages and log lines name the file by at most 100 characters of its path.
  const std::string display_name = level::QuoteInput(request->path());
  const std::string level_id = level::QuoteInput(request->level_id());
  const auto start = std::chrono::steady_clock::now();
  auto part_rules = PartRulesFromProto(request->part_rules());
  if (!part_rules.ok()) return ToGrpcStatus(part_rules.status());
  auto mesh = level::LoadLevelFile(*path, display_name, load_limits_);
  if (!mesh.ok()) {
    spdlog::warn("LoadLevel '{}' refused: {}", level_id, CapStatusMessage(mesh.status().message()));
    return ToGrpcStatus(mesh.status());
  }
  mesh->part_ids = level::AssignParts(*mesh, *part_rules);
  const bool replaces = store_->Get(request->level_id()) != nullptr;
  auto info =
      store_->Commit(request->level_id(), *mesh, *rules, display_name, MillisecondsSince(start));
  if (!info.ok()) return ToGrpcStatus(info.status());
  stats_.loads_committed.fetch_add(1, std::memory_order_relaxed);
  if (replaces) stats_.reloads.fetch_add(1, std::memory_order_relaxed);
  spdlog::info("level '{}' v{} loaded from {}: {} triangles, {:.1f} ms", level_id, info->version,
               display_name, info->triangle_count, info->build_ms);
  ToProto(*info, response);
  return grpc::Status::OK;
}

grpc::Status LevelService::OpenUpload(grpc::ServerContext* context) {
  {
    std::lock_guard lock(uploads_mutex_);
    if (shutting_down_) {
      return ToGrpcStatus({core::StatusCode::kUnavailable, "server is shutting down"});
    }
    if (open_uploads_.size() >= limits_.max_concurrent_uploads) {
      return {grpc::StatusCode::RESOURCE_EXHAUSTED,
              fmt::format("max_concurrent_uploads {} reached: that many UploadLevel calls are in "
                          "progress on this server; try again when one has ended",
                          limits_.max_concurrent_uploads)};
    }
    const Clock::time_point now = Clock::now();
    open_uploads_[context] = UploadClock{now, now};
  }
  watchdog_wake_.notify_all();
  return grpc::Status::OK;
}

void LevelService::UploadProgress(grpc::ServerContext* context, bool receiving) {
  std::lock_guard lock(uploads_mutex_);
  auto it = open_uploads_.find(context);
  if (it == open_uploads_.end()) return;
  it->second.last_message = Clock::now();
  it->second.receiving = receiving;
}

std::string LevelService::UploadEndedBy(grpc::ServerContext* context) {
  std::lock_guard lock(uploads_mutex_);
  auto it = open_uploads_.find(context);
  return it != open_uploads_.end() ? it->second.ended_by : std::string();
}

void LevelService::RunWatchdog() {
  std::unique_lock lock(uploads_mutex_);
  while (!stopping_) {
    const Clock::time_point now = Clock::now();
    Clock::time_point next = now + std::chrono::hours(1);
    for (auto& [context, clock] : open_uploads_) {
      if (!clock.receiving || !clock.ended_by.empty()) continue;
      const Clock::time_point open_until = clock.opened + upload_max_open_;
      const Clock::time_point idle_until = clock.last_message + upload_max_idle_;
      if (now >= open_until) {
        clock.ended_by = fmt::format(
            "upload_max_open_s {} reached: the upload was still sending after {} s; nothing was "
            "committed",
            limits_.upload_max_open_s, limits_.upload_max_open_s);
      } else if (now >= idle_until) {
        clock.ended_by = fmt::format(
            "upload_max_idle_s {} reached: the upload sent nothing for {} s; nothing was "
            "committed",
            limits_.upload_max_idle_s, limits_.upload_max_idle_s);
      } else {
        next = std::min({next, open_until, idle_until});
        continue;
      }
      // Ends the call with this status on the wire (ServerContext::TryCancel could only send
      // CANCELLED) and makes the handler's blocked Read return false. The context stays valid:
      // its handler erases it under this lock before returning.
      grpc_call_cancel_with_status(context->c_call(), GRPC_STATUS_RESOURCE_EXHAUSTED,
                                   clock.ended_by.c_str(), nullptr);
    }
    watchdog_wake_.wait_until(lock, next);
  }
}

void LevelService::CloseUpload(grpc::ServerContext* context) {
  std::lock_guard lock(uploads_mutex_);
  open_uploads_.erase(context);
}

void LevelService::BeginShutdown() {
  std::lock_guard lock(uploads_mutex_);
  shutting_down_ = true;
  // Each context stays valid while it is in the map: its handler removes it (under this lock)
  // before returning.
  for (auto& [context, clock] : open_uploads_) context->TryCancel();
}

grpc::Status LevelService::UploadLevel(grpc::ServerContext* context,
                                       grpc::ServerReader<pb::UploadLevelChunk>* reader,
                                       pb::LevelInfo* response) {
  if (grpc::Status s = OpenUpload(context); !s.ok()) return s;
  // Declared before `mesh`, so it runs after the mesh is freed: upload_bytes_held drops to what
  // the other uploads hold only once this one's memory is gone.
  struct UploadScope {
    LevelService* service;
    grpc::ServerContext* context;
    int64_t held_bytes = 0;
    ~UploadScope() {
      service->stats_.upload_bytes_held.fetch_sub(held_bytes, std::memory_order_relaxed);
      service->stats_.active_uploads.fetch_sub(1, std::memory_order_relaxed);
      service->CloseUpload(context);
    }
  } scope{this, context};
  stats_.active_uploads.fetch_add(1, std::memory_order_relaxed);

  // The watchdog ended the call (upload_max_open_s or upload_max_idle_s): its status is already
  // on the wire; the same one is returned.
  const auto ended_by_watchdog = [&](std::string message) {
    stats_.uploads_abandoned.fetch_add(1, std::memory_order_relaxed);
    spdlog::warn("upload ended by the server: {}", message);
    return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED, std::move(message));
  };
  pb::UploadLevelChunk chunk;
  const bool got_header = reader->Read(&chunk);
  if (std::string ended = UploadEndedBy(context); !ended.empty()) {
    return ended_by_watchdog(std::move(ended));
  }
  UploadProgress(context, true);
  if (!got_header || !chunk.has_header()) {
    return {grpc::StatusCode::INVALID_ARGUMENT, "the first UploadLevel message must be a header"};
  }
  const pb::UploadLevelHeader header = chunk.header();
  if (grpc::Status s = CheckLevelId(header.level_id()); !s.ok()) return s;
  const std::string level_id = level::QuoteInput(header.level_id());
  const uint64_t expected = header.expected_triangle_count();  // 0: not given
  if (expected > limits_.max_triangles) {
    return {grpc::StatusCode::RESOURCE_EXHAUSTED,
            fmt::format("header.expected_triangle_count is {} (limit {})", expected,
                        limits_.max_triangles)};
  }
  auto rules = FromProto(header.layer_rules());
  if (!rules.ok()) return ToGrpcStatus(rules.status());
  const auto start = std::chrono::steady_clock::now();
  // Grows with the chunks that arrive; never reserved from `expected`, which is only a claim.
  level::MeshData mesh;
  uint64_t bytes = 0;
  size_t chunk_index = 0;
  const auto abandoned = [&](const char* when) {
    stats_.uploads_abandoned.fetch_add(1, std::memory_order_relaxed);
    spdlog::warn(
        "upload of level '{}' abandoned {} after {} chunks, {} triangles (cancelled, past its "
        "deadline or disconnected): nothing committed",
        level_id, when, chunk_index, mesh.triangle_count());
    return grpc::Status(grpc::StatusCode::CANCELLED, "the upload was cancelled");
  };
  while (reader->Read(&chunk)) {
    UploadProgress(context, true);
    if (!chunk.has_mesh()) {
      return {grpc::StatusCode::INVALID_ARGUMENT,
              fmt::format("chunks[{}] is not a mesh (only the first message is a header)",
                          chunk_index)};
    }
    bytes += chunk.ByteSizeLong();
    if (bytes > limits_.max_upload_bytes) {
      return {grpc::StatusCode::RESOURCE_EXHAUSTED,
              fmt::format("upload is over {} bytes at chunks[{}]", limits_.max_upload_bytes,
                          chunk_index)};
    }
    if (core::Status s = AppendMeshChunk(chunk.mesh(), chunk_index, &mesh); !s.ok()) {
      return ToGrpcStatus(s);
    }
    const int64_t held =
        static_cast<int64_t>((mesh.positions.capacity() + mesh.indices.capacity()) * sizeof(float));
    stats_.upload_bytes_held.fetch_add(held - scope.held_bytes, std::memory_order_relaxed);
    scope.held_bytes = held;
    if (mesh.triangle_count() > limits_.max_triangles) {
      return {grpc::StatusCode::RESOURCE_EXHAUSTED,
              fmt::format("upload is over {} triangles at chunks[{}]", limits_.max_triangles,
                          chunk_index)};
    }
    if (expected > 0 && mesh.triangle_count() > expected) {
      return {grpc::StatusCode::INVALID_ARGUMENT,
              fmt::format("chunks[{}] brings the upload to {} triangles, more than "
                          "header.expected_triangle_count {}; nothing was committed",
                          chunk_index, mesh.triangle_count(), expected)};
    }
    ++chunk_index;
  }
  // Read is false both when the client half-closed (the upload is complete) and when the call
  // broke (cancelled, deadline, connection lost, ended by the watchdog); only the first may
  // commit. From here on the watchdog leaves the call alone: the client has sent everything.
  UploadProgress(context, false);
  if (std::string ended = UploadEndedBy(context); !ended.empty()) {
    return ended_by_watchdog(std::move(ended));
  }
  if (context->IsCancelled()) return abandoned("while receiving");
  if (expected > 0 && mesh.triangle_count() != expected) {
    return {grpc::StatusCode::INVALID_ARGUMENT,
            fmt::format("the upload ended with {} triangles but header.expected_triangle_count is "
                        "{}; nothing was committed",
                        mesh.triangle_count(), expected)};
  }
  // The call can still break while the level is built: checked again just before the swap.
  const auto still_wanted = [&] {
    return context->IsCancelled()
               ? core::Status(core::StatusCode::kUnavailable, "the client went away")
               : core::Status::Ok();
  };
  mesh.part_ids = level::AssignParts(mesh, {});  // the chunks' part ids
  const bool replaces = store_->Get(header.level_id()) != nullptr;
  auto info = store_->Commit(header.level_id(), mesh, *rules, "upload:" + level_id,
                             MillisecondsSince(start), still_wanted);
  if (!info.ok()) {
    if (context->IsCancelled()) return abandoned("while building");
    return ToGrpcStatus(info.status());
  }
  stats_.uploads_committed.fetch_add(1, std::memory_order_relaxed);
  if (replaces) stats_.reloads.fetch_add(1, std::memory_order_relaxed);
  spdlog::info("level '{}' v{} uploaded: {} chunks, {} triangles, {:.1f} ms", level_id,
               info->version, chunk_index, info->triangle_count, info->build_ms);
  ToProto(*info, response);
  return grpc::Status::OK;
}

grpc::Status LevelService::UnloadLevel(grpc::ServerContext*, const pb::UnloadLevelRequest* request,
                                       pb::UnloadLevelResponse*) {
  const std::string level_id = level::QuoteInput(request->level_id());
  if (!store_->Unload(request->level_id())) {
    return ToGrpcStatus(core::NotFound(fmt::format("level '{}' is not loaded", level_id)));
  }
  spdlog::info("level '{}' unloaded", level_id);
  return grpc::Status::OK;
}

grpc::Status LevelService::ListLevels(grpc::ServerContext*, const pb::ListLevelsRequest*,
                                      pb::ListLevelsResponse* response) {
  for (const level::LevelInfo& info : store_->List()) ToProto(info, response->add_levels());
  return grpc::Status::OK;
}

grpc::Status LevelService::Raycast(grpc::ServerContext*, const pb::RaycastRequest* request,
                                   pb::RaycastResponse* response) {
  std::shared_ptr<const level::Level> level = store_->Get(request->level_id());
  if (!level) {
    return ToGrpcStatus(core::NotFound(
        fmt::format("level '{}' is not loaded", level::QuoteInput(request->level_id()))));
  }
  std::vector<core::GroundRay> rays;
  if (core::Status s = FromProto(*request, limits_, &rays); !s.ok()) return ToGrpcStatus(s);
  std::vector<core::GroundHit> hits(rays.size());
  if (request->parts_size() > 0) {
    // Moved parts: a top level of this call's own (the level is never changed).
    std::vector<core::PartMotion> parts;
    if (core::Status s = FromProto(request->parts(), "parts", &parts); !s.ok()) {
      return ToGrpcStatus(s);
    }
    level::PosedLevel posed(level);
    if (core::Status s = posed.SetParts(parts, "parts"); !s.ok()) return ToGrpcStatus(s);
    posed.CastRays(rays, hits);
  } else {
    level->CastRays(rays, hits);
  }
  response->mutable_hits()->Reserve(static_cast<int>(hits.size()));
  for (const core::GroundHit& hit : hits) ToProto(hit, response->add_hits());
  response->set_level_version(level->info().version);
  return grpc::Status::OK;
}

}  // namespace footfall::service

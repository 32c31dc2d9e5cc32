#include "tests/load/level_client.h"

#include <algorithm>
#include <chrono>
#include <unordered_map>

namespace footfall::load {
namespace {

constexpr uint32_t kMaxChunkTriangles = 65'536;

void SetDeadline(grpc::ClientContext* context, int timeout_ms) {
  context->set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(timeout_ms));
}

// Triangles [first, first + count) of `mesh` as one self-contained chunk.
pb::UploadLevelChunk Chunk(const level::MeshData& mesh, const level::MeshGroup* group, size_t first,
                           size_t count) {
  pb::UploadLevelChunk chunk;
  pb::MeshChunk* out = chunk.mutable_mesh();
  if (group != nullptr) {
    if (!group->names.empty()) out->set_name(group->names.front());
    if (group->explicit_layer >= 0) out->set_layer(static_cast<uint32_t>(group->explicit_layer));
  }
  std::unordered_map<uint32_t, uint32_t> local;
  for (size_t i = 3 * first; i < 3 * (first + count); ++i) {
    const uint32_t global = mesh.indices[i];
    auto [it, inserted] = local.try_emplace(global, static_cast<uint32_t>(local.size()));
    if (inserted) {
      for (int axis = 0; axis < 3; ++axis) out->add_positions(mesh.positions[3 * global + axis]);
    }
    out->add_indices(it->second);
  }
  return chunk;
}

}  // namespace

grpc::Status UploadMesh(pb::LevelService::Stub* stub, const std::string& level_id,
                        const level::MeshData& mesh, int timeout_ms, pb::LevelInfo* info) {
  grpc::ClientContext context;
  SetDeadline(&context, timeout_ms);
  std::unique_ptr<grpc::ClientWriter<pb::UploadLevelChunk>> writer =
      stub->UploadLevel(&context, info);
  pb::UploadLevelChunk header;
  header.mutable_header()->set_level_id(level_id);
  header.mutable_header()->set_expected_triangle_count(mesh.triangle_count());
  bool ok = writer->Write(header);
  const auto send_range = [&](const level::MeshGroup* group, size_t first, size_t count) {
    for (size_t begin = first; ok && begin < first + count; begin += kMaxChunkTriangles) {
      const size_t n = std::min<size_t>(kMaxChunkTriangles, first + count - begin);
      ok = writer->Write(Chunk(mesh, group, begin, n));
    }
  };
  if (mesh.groups.empty()) {
    send_range(nullptr, 0, mesh.triangle_count());
  } else {
    for (const level::MeshGroup& group : mesh.groups) {
      send_range(&group, group.first_triangle, group.triangle_count);
    }
  }
  writer->WritesDone();
  return writer->Finish();
}

grpc::Status FindLevel(pb::LevelService::Stub* stub, const std::string& level_id,
                       pb::LevelInfo* info) {
  grpc::ClientContext context;
  SetDeadline(&context, 10'000);
  pb::ListLevelsResponse response;
  grpc::Status status = stub->ListLevels(&context, pb::ListLevelsRequest(), &response);
  if (!status.ok()) return status;
  for (const pb::LevelInfo& level : response.levels()) {
    if (level.level_id() == level_id) {
      *info = level;
      return grpc::Status::OK;
    }
  }
  return {grpc::StatusCode::NOT_FOUND, "level '" + level_id + "' is not loaded"};
}

void RemoteGround::CastRays(std::span<const core::GroundRay> rays,
                            std::span<core::GroundHit> hits) const {
  pb::RaycastRequest request;
  request.set_level_id(level_id_);
  for (const core::GroundRay& ray : rays) {
    pb::Ray* out = request.add_rays();
    out->mutable_origin()->set_x(ray.origin.x);
    out->mutable_origin()->set_y(ray.origin.y);
    out->mutable_origin()->set_z(ray.origin.z);
    out->mutable_direction()->set_x(ray.direction.x);
    out->mutable_direction()->set_y(ray.direction.y);
    out->mutable_direction()->set_z(ray.direction.z);
    out->set_max_distance_m(ray.max_distance_m);
    out->set_layer_mask(ray.layer_mask);
  }
  grpc::ClientContext context;
  SetDeadline(&context, 10'000);
  pb::RaycastResponse response;
  const grpc::Status status = stub_->Raycast(&context, request, &response);
  if (!status.ok() || response.hits_size() != static_cast<int>(rays.size())) {
    ++failures_;
    std::fill(hits.begin(), hits.end(), core::GroundHit{});
    return;
  }
  for (size_t i = 0; i < rays.size(); ++i) {
    const pb::RayHit& in = response.hits(static_cast<int>(i));
    core::GroundHit& hit = hits[i];
    hit.hit = in.hit();
    hit.distance_m = in.distance_m();
    hit.point = {in.point().x(), in.point().y(), in.point().z()};
    hit.normal = {in.normal().x(), in.normal().y(), in.normal().z()};
    hit.layer = in.layer();
    hit.triangle_index = in.triangle_index();
  }
}

}  // namespace footfall::load

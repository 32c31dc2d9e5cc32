// The C ABI (footfall/footfall.h) on the C++ API. Every entry point catches everything: no
// exception (std::bad_alloc included) ever unwinds into C, C# or an engine.
#include <algorithm>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "footfall/client.h"
#include "footfall/engine_frame.h"
#include "footfall/footfall.h"
#include "footfall/session.h"

struct ff_client {
  std::unique_ptr<footfall::Client> client;
  mutable std::mutex error_mutex;
  std::string error;
};

// Each piece of scratch state has its own mutex, so that a Correct waiting for its answer on
// one thread never holds up ff_session_submit or ff_session_latest on the game thread.
struct ff_session {
  std::unique_ptr<footfall::Session> session;
  mutable std::mutex error_mutex;
  std::string error;
  std::mutex submit_mutex;
  footfall::PoseFrame submit_frame;  // the C frame in C++ form (capacity reused)
  std::mutex correct_mutex;
  footfall::PoseFrame correct_frame;
  footfall::CorrectionFrame correct_answer;
  mutable std::mutex answer_mutex;
  footfall::CorrectionFrame answer;  // the answer last handed out (for character errors)
  std::mutex parts_mutex;
  std::vector<footfall::PartTransform> parts;  // ff_session_set_parts: for the next frame
};

namespace {

using footfall::EngineFrame;

ff_status ToC(footfall::StatusCode code) { return static_cast<ff_status>(code); }

EngineFrame FromC(ff_engine_frame frame) {
  switch (frame) {
    case FF_FRAME_UNITY:
      return EngineFrame::kUnity;
    case FF_FRAME_UNREAL:
      return EngineFrame::kUnreal;
    case FF_FRAME_CANONICAL:
      break;
  }
  return EngineFrame::kCanonical;
}
bool ValidFrame(int frame) { return frame >= FF_FRAME_CANONICAL && frame <= FF_FRAME_UNREAL; }

footfall::Vec3 FromC(ff_vec3 v) { return {v.x, v.y, v.z}; }
footfall::Quat FromC(ff_quat q) { return {q.x, q.y, q.z, q.w}; }
ff_vec3 ToC(const footfall::Vec3& v) { return {v.x, v.y, v.z}; }
ff_quat ToC(const footfall::Quat& q) { return {q.x, q.y, q.z, q.w}; }

// Moves the parts set by ff_session_set_parts into `frame` (sent once).
void TakeParts(ff_session* session, footfall::PoseFrame* frame) {
  std::lock_guard lock(session->parts_mutex);
  frame->parts.swap(session->parts);
  session->parts.clear();
}

void CopyString(const std::string& from, char* to, size_t size) {
  if (!to || size == 0) return;
  const size_t n = std::min(from.size(), size - 1);
  std::memcpy(to, from.data(), n);
  to[n] = '\0';
}

template <typename Handle>
ff_status Fail(Handle* handle, ff_status code, std::string message) {
  if (handle) {
    std::lock_guard lock(handle->error_mutex);
    handle->error = std::move(message);
  }
  return code;
}
template <typename Handle>
ff_status Report(Handle* handle, const footfall::Status& status) {
  std::lock_guard lock(handle->error_mutex);
  handle->error = status.ok() ? std::string() : status.message();
  return ToC(status.code());
}

void ToLevelInfo(const footfall::LevelInfo& in, ff_level_info* out) {
  std::memset(out, 0, sizeof(*out));
  CopyString(in.level_id, out->level_id, sizeof(out->level_id));
  out->version = in.version;
  out->triangle_count = in.triangle_count;
  out->vertex_count = in.vertex_count;
  out->bounds_min = ToC(in.bounds_min);
  out->bounds_max = ToC(in.bounds_max);
  out->memory_bytes = in.memory_bytes;
  out->build_ms = in.build_ms;
}

footfall::SolverSettings FromC(const ff_solver_settings& s) {
  footfall::SolverSettings out;
  const uint32_t set = s.set_fields;
  if (set & FF_SET_ALGORITHM) out.algorithm = static_cast<footfall::Algorithm>(s.algorithm);
  if (set & FF_SET_FOOT_HEIGHT) out.foot_height_m = s.foot_height_m;
  if (set & FF_SET_TOE_HEIGHT) out.toe_height_m = s.toe_height_m;
  if (set & FF_SET_RAY_START_ABOVE) out.ray_start_above_m = s.ray_start_above_m;
  if (set & FF_SET_RAY_LENGTH_BELOW) out.ray_length_below_m = s.ray_length_below_m;
  if (set & FF_SET_IK_LAYER_MASK) out.ik_layer_mask = s.ik_layer_mask;
  if (set & FF_SET_FOOT_LOCK) out.foot_lock = s.foot_lock != 0;
  if (set & FF_SET_BODY_LAYER_MASK) out.body_layer_mask = s.body_layer_mask;
  if (set & FF_SET_PROBE_COUNT) out.probe_count = s.probe_count;
  if (set & FF_SET_MAX_FOOT_ANGLE) out.max_foot_angle_deg = s.max_foot_angle_deg;
  if (set & FF_SET_SMOOTHING) out.smoothing_hz = s.smoothing_hz;
  if (set & FF_SET_LOCK_RELEASE_DISTANCE) out.lock_release_distance_m = s.lock_release_distance_m;
  if (set & FF_SET_PELVIS) out.pelvis = s.pelvis != 0;
  if (set & FF_SET_PELVIS_MAX_OFFSET) out.pelvis_max_offset_m = s.pelvis_max_offset_m;
  if (set & FF_SET_PLANT_PREDICTION) out.plant_prediction = s.plant_prediction != 0;
  if (set & FF_SET_LEG_LENGTH) out.leg_length_m = s.leg_length_m;
  if (set & FF_SET_PROBE_HEEL_OFFSET) out.probe_heel_offset_m = s.probe_heel_offset_m;
  if (set & FF_SET_PROBE_BALL_OFFSET) out.probe_ball_offset_m = s.probe_ball_offset_m;
  if (set & FF_SET_PROBE_SIDE_OFFSET) out.probe_side_offset_m = s.probe_side_offset_m;
  if (set & FF_SET_LOCK_BLEND_TIME) out.lock_blend_time_s = s.lock_blend_time_s;
  if (set & FF_SET_PELVIS_MAX_SPEED) out.pelvis_max_speed_mps = s.pelvis_max_speed_mps;
  if (set & FF_SET_STEP_MIN_HEIGHT) out.step_min_height_m = s.step_min_height_m;
  if (set & FF_SET_STEP_MAX_HEIGHT) out.step_max_height_m = s.step_max_height_m;
  if (set & FF_SET_CONTACT_HEIGHT) out.contact_height_m = s.contact_height_m;
  if (set & FF_SET_CONTACT_RELEASE_HEIGHT) {
    out.contact_release_height_m = s.contact_release_height_m;
  }
  if (set & FF_SET_CONTACT_SPEED) out.contact_speed_mps = s.contact_speed_mps;
  if (set & FF_SET_CONTACT_RELEASE_SPEED) {
    out.contact_release_speed_mps = s.contact_release_speed_mps;
  }
  if (set & FF_SET_CAPSULE_RADIUS) out.capsule_radius_m = s.capsule_radius_m;
  if (set & FF_SET_STEP_LOOK_AHEAD) out.step_look_ahead_s = s.step_look_ahead_s;
  if (set & FF_SET_PLANTED_MAX_SPEED) out.planted_max_speed_mps = s.planted_max_speed_mps;
  return out;
}

// The checks the C types need beyond the server's (which sees only the proto's enum): an
// algorithm outside the enum would otherwise be sent as unspecified.
// `prefix` names the struct in the message ("settings.", or "characters[i].settings." when
// `character` >= 0); it is only built on failure (submit runs every frame).
bool CheckSettings(const ff_solver_settings& s, const char* prefix, long character,
                   std::string* error) {
  if ((s.set_fields & FF_SET_ALGORITHM) && (s.algorithm < 0 || s.algorithm > 2)) {
    *error = (character >= 0 ? "characters[" + std::to_string(character) + "]." : std::string()) +
             prefix + "algorithm is " + std::to_string(s.algorithm) +
             " (must be 0 unspecified, 1 ankle or 2 toes)";
    return false;
  }
  return true;
}

// Builds `*frame` from the C arrays. False (with a message) when the counts disagree or a
// settings struct cannot be sent.
bool BuildFrame(const ff_frame_header* header, const ff_character_pose* characters,
                size_t character_count, const ff_foot_pose* feet, size_t foot_count,
                footfall::PoseFrame* frame, std::string* error) {
  size_t total = 0;
  for (size_t i = 0; i < character_count; ++i) total += characters[i].foot_count;
  if (total != foot_count || (character_count > 0 && !characters) || (foot_count > 0 && !feet)) {
    *error = "characters name " + std::to_string(total) + " feet, the foot array holds " +
             std::to_string(foot_count);
    return false;
  }
  if (header && header->settings && !CheckSettings(*header->settings, "settings.", -1, error)) {
    return false;
  }
  for (size_t i = 0; i < character_count; ++i) {
    if (characters[i].settings &&
        !CheckSettings(*characters[i].settings, "settings.", static_cast<long>(i), error)) {
      return false;
    }
  }
  footfall::PoseFrame& f = *frame;
  f.level_id = header && header->level_id ? header->level_id : "";
  f.frame_id = header ? header->frame_id : 0;
  f.time_s = header ? header->time_s : 0.0;
  f.settings.reset();
  if (header && header->settings) f.settings = FromC(*header->settings);
  f.characters.resize(character_count);
  const ff_foot_pose* foot = feet;
  for (size_t i = 0; i < character_count; ++i) {
    const ff_character_pose& in = characters[i];
    footfall::CharacterPose& c = f.characters[i];
    c.character_id = in.character_id;
    c.root_position = FromC(in.root_position);
    c.root_rotation = FromC(in.root_rotation);
    c.root_velocity = FromC(in.root_velocity);
    c.settings.reset();
    if (in.settings) c.settings = FromC(*in.settings);
    c.feet.resize(in.foot_count);
    for (uint32_t k = 0; k < in.foot_count; ++k, ++foot) {
      footfall::FootPose& p = c.feet[k];
      p.ankle_position = FromC(foot->ankle_position);
      p.ankle_rotation = FromC(foot->ankle_rotation);
      p.toe_position.reset();
      if (foot->has_toe_position) p.toe_position = FromC(foot->toe_position);
      p.contact_weight.reset();
      if (foot->has_contact_weight) p.contact_weight = foot->contact_weight;
      p.hip_position.reset();
      if (foot->has_hip_position) p.hip_position = FromC(foot->hip_position);
      p.leg_length_m.reset();
      if (foot->has_leg_length) p.leg_length_m = foot->leg_length_m;
    }
  }
  return true;
}

// Writes `answer` into the caller's arrays (as far as they reach).
void WriteAnswer(const footfall::CorrectionFrame& answer, ff_correction_info* info,
                 ff_character_correction* characters, size_t character_capacity,
                 ff_foot_correction* feet, size_t foot_capacity) {
  size_t total_feet = 0;
  for (const auto& c : answer.characters) total_feet += c.feet.size();
  if (info) {
    info->frame_id = answer.frame_id;
    info->level_version = answer.level_version;
    info->character_count = answer.characters.size();
    info->foot_count = total_feet;
    info->frame_error = answer.error.empty() ? FF_OK : static_cast<ff_status>(answer.error_code);
    if (!answer.error.empty() && info->frame_error == FF_OK) info->frame_error = FF_UNKNOWN;
  }
  size_t foot = 0;
  for (size_t i = 0; i < answer.characters.size(); ++i) {
    const footfall::CharacterCorrection& c = answer.characters[i];
    if (characters && i < character_capacity) {
      ff_character_correction& o = characters[i];
      o.character_id = c.character_id;
      o.pelvis_offset = ToC(c.pelvis_offset);
      o.first_foot = static_cast<uint32_t>(foot);
      o.foot_count = static_cast<uint32_t>(c.feet.size());
      o.has_error = !c.error.empty();
      o.grounded = c.ground.grounded;
      o.ground_height = c.ground.ground_height_m;
      o.slope_deg = c.ground.slope_deg;
    }
    for (const footfall::FootCorrection& f : c.feet) {
      if (feet && foot < foot_capacity) {
        ff_foot_correction& o = feet[foot];
        o.ik_position = ToC(f.ik_position);
        o.ik_rotation = ToC(f.ik_rotation);
        o.position_weight = f.position_weight;
        o.rotation_weight = f.rotation_weight;
        o.grounded = f.grounded;
        o.locked = f.locked;
        o.ground_point = ToC(f.ground_point);
        o.ground_normal = ToC(f.ground_normal);
        o.ground_layer = f.ground_layer;
        o.contact_weight = f.contact_weight;
        o.plant_predicted = f.plant_predicted;
        o.plant_point = ToC(f.plant_point);
        o.plant_time_s = f.plant_time_s;
      }
      ++foot;
    }
  }
}

}  // namespace

extern "C" {

int ff_abi_version(void) { return FF_ABI_VERSION; }

const char* ff_status_name(ff_status status) {
  return footfall::StatusCodeName(static_cast<footfall::StatusCode>(status));
}

ff_vec3 ff_position_to_canonical(ff_engine_frame frame, ff_vec3 p) {
  return ToC(footfall::PositionToCanonical(FromC(frame), FromC(p)));
}
ff_vec3 ff_position_from_canonical(ff_engine_frame frame, ff_vec3 p) {
  return ToC(footfall::PositionFromCanonical(FromC(frame), FromC(p)));
}
ff_vec3 ff_direction_to_canonical(ff_engine_frame frame, ff_vec3 d) {
  return ToC(footfall::DirectionToCanonical(FromC(frame), FromC(d)));
}
ff_vec3 ff_direction_from_canonical(ff_engine_frame frame, ff_vec3 d) {
  return ToC(footfall::DirectionFromCanonical(FromC(frame), FromC(d)));
}
ff_quat ff_orientation_to_canonical(ff_engine_frame frame, ff_quat q) {
  return ToC(footfall::OrientationToCanonical(FromC(frame), FromC(q)));
}
ff_quat ff_orientation_from_canonical(ff_engine_frame frame, ff_quat q) {
  return ToC(footfall::OrientationFromCanonical(FromC(frame), FromC(q)));
}

void ff_client_options_init(ff_client_options* options) {
  if (!options) return;
  const footfall::ClientOptions d;
  options->connect_timeout_ms = static_cast<int32_t>(d.connect_timeout.count());
  options->require_connection = d.require_connection;
  options->call_timeout_ms = static_cast<int32_t>(d.call_timeout.count());
  options->level_timeout_ms = static_cast<int32_t>(d.level_timeout.count());
  options->reconnect_min_ms = static_cast<int32_t>(d.reconnect_min.count());
  options->reconnect_max_ms = static_cast<int32_t>(d.reconnect_max.count());
}

void ff_client_security_init(ff_client_security* security) {
  if (!security) return;
  *security = ff_client_security{};
}

ff_status ff_client_connect(const char* address, const ff_client_options* options, ff_client** out,
                            char* error, size_t error_size) {
  return ff_client_connect_secure(address, options, nullptr, out, error, error_size);
}

ff_status ff_client_connect_secure(const char* address, const ff_client_options* options,
                                   const ff_client_security* security, ff_client** out, char* error,
                                   size_t error_size) {
  try {
    if (out) *out = nullptr;
    if (!address || !out) {
      CopyString("address and out must not be NULL", error, error_size);
      return FF_INVALID_ARGUMENT;
    }
    ff_client_options o;
    ff_client_options_init(&o);
    if (options) o = *options;
    footfall::ClientOptions co;
    co.connect_timeout = std::chrono::milliseconds(o.connect_timeout_ms);
    co.require_connection = o.require_connection != 0;
    co.call_timeout = std::chrono::milliseconds(o.call_timeout_ms);
    co.level_timeout = std::chrono::milliseconds(o.level_timeout_ms);
    co.reconnect_min = std::chrono::milliseconds(o.reconnect_min_ms);
    co.reconnect_max = std::chrono::milliseconds(o.reconnect_max_ms);
    if (security) {
      const auto text = [](const char* s) { return s ? std::string(s) : std::string(); };
      co.tls = security->tls != 0;
      co.tls_root_certs_pem = text(security->tls_root_certs_pem);
      co.tls_client_cert_pem = text(security->tls_client_cert_pem);
      co.tls_client_key_pem = text(security->tls_client_key_pem);
      co.tls_server_name = text(security->tls_server_name);
      co.auth_token = text(security->auth_token);
    }
    auto client = footfall::Client::Connect(address, co);
    if (!client.ok()) {
      CopyString(client.status().message(), error, error_size);
      return ToC(client.status().code());
    }
    auto handle = std::make_unique<ff_client>();
    handle->client = std::move(*client);
    *out = handle.release();
    CopyString("", error, error_size);
    return FF_OK;
  } catch (...) {
    CopyString("internal error (out of memory?)", error, error_size);
    return FF_INTERNAL;
  }
}

void ff_client_close(ff_client* client) { delete client; }

const char* ff_client_error_message(const ff_client* client) {
  if (!client) return "client is NULL";
  std::lock_guard lock(client->error_mutex);
  return client->error.c_str();
}

ff_status ff_client_load_level(ff_client* client, const char* level_id, const char* path,
                               ff_level_info* info) {
  if (!client) return FF_INVALID_ARGUMENT;
  try {
    if (!level_id || !path) return Fail(client, FF_INVALID_ARGUMENT, "level_id and path required");
    footfall::LoadLevelRequest request;
    request.level_id = level_id;
    request.path = path;
    auto result = client->client->LoadLevel(request);
    if (result.ok() && info) ToLevelInfo(*result, info);
    return Report(client, result.status());
  } catch (...) {
    return Fail(client, FF_INTERNAL, "internal error (out of memory?)");
  }
}

ff_status ff_client_upload_mesh(ff_client* client, const char* level_id, ff_engine_frame frame,
                                const float* positions, size_t position_float_count,
                                const uint32_t* indices, size_t index_count, uint32_t layer,
                                ff_level_info* info) {
  if (!client) return FF_INVALID_ARGUMENT;
  try {
    if (!level_id || !ValidFrame(frame) || (position_float_count > 0 && !positions) ||
        (index_count > 0 && !indices)) {
      return Fail(client, FF_INVALID_ARGUMENT, "level_id, frame or arrays invalid");
    }
    footfall::UploadLevelRequest request;
    request.level_id = level_id;
    footfall::Mesh& mesh = request.meshes.emplace_back();
    mesh.name = level_id;
    mesh.layer = layer;
    mesh.positions.assign(positions, positions + position_float_count);
    mesh.indices.assign(indices, indices + index_count);
    auto result = client->client->UploadLevel(request, FromC(frame));
    if (result.ok() && info) ToLevelInfo(*result, info);
    return Report(client, result.status());
  } catch (...) {
    return Fail(client, FF_INTERNAL, "internal error (out of memory?)");
  }
}

ff_status ff_client_upload_meshes(ff_client* client, const char* level_id, ff_engine_frame frame,
                                  const ff_mesh* meshes, size_t count, ff_level_info* info) {
  return ff_client_upload_part_meshes(client, level_id, frame, meshes, nullptr, count, info);
}

ff_status ff_client_upload_part_meshes(ff_client* client, const char* level_id,
                                       ff_engine_frame frame, const ff_mesh* meshes,
                                       const uint32_t* part_ids, size_t count,
                                       ff_level_info* info) {
  if (!client) return FF_INVALID_ARGUMENT;
  try {
    if (!level_id || !ValidFrame(frame) || (count > 0 && !meshes)) {
      return Fail(client, FF_INVALID_ARGUMENT, "level_id, frame or meshes invalid");
    }
    footfall::UploadLevelRequest request;
    request.level_id = level_id;
    request.meshes.resize(count);
    for (size_t i = 0; i < count; ++i) {
      const ff_mesh& in = meshes[i];
      if ((in.position_float_count > 0 && !in.positions) || (in.index_count > 0 && !in.indices)) {
        return Fail(client, FF_INVALID_ARGUMENT,
                    "meshes[" + std::to_string(i) + "] has a count without its array");
      }
      footfall::Mesh& mesh = request.meshes[i];
      mesh.name = in.name && in.name[0] ? in.name : "mesh" + std::to_string(i);
      mesh.layer = in.layer;
      mesh.positions.assign(in.positions, in.positions + in.position_float_count);
      mesh.indices.assign(in.indices, in.indices + in.index_count);
      mesh.part_id = part_ids != nullptr ? part_ids[i] : 0u;
    }
    auto result = client->client->UploadLevel(request, FromC(frame));
    if (result.ok() && info) ToLevelInfo(*result, info);
    return Report(client, result.status());
  } catch (...) {
    return Fail(client, FF_INTERNAL, "internal error (out of memory?)");
  }
}

ff_status ff_client_unload_level(ff_client* client, const char* level_id) {
  if (!client) return FF_INVALID_ARGUMENT;
  try {
    if (!level_id) return Fail(client, FF_INVALID_ARGUMENT, "level_id required");
    return Report(client, client->client->UnloadLevel(level_id));
  } catch (...) {
    return Fail(client, FF_INTERNAL, "internal error (out of memory?)");
  }
}

ff_status ff_client_list_levels(ff_client* client, ff_level_info* levels, size_t capacity,
                                size_t* count) {
  if (!client) return FF_INVALID_ARGUMENT;
  try {
    auto result = client->client->ListLevels();
    if (result.ok()) {
      if (count) *count = result->size();
      for (size_t i = 0; i < result->size() && i < capacity && levels; ++i) {
        ToLevelInfo((*result)[i], &levels[i]);
      }
    }
    return Report(client, result.status());
  } catch (...) {
    return Fail(client, FF_INTERNAL, "internal error (out of memory?)");
  }
}

ff_status ff_client_raycast(ff_client* client, const char* level_id, ff_engine_frame frame,
                            const ff_ray* rays, size_t count, ff_ray_hit* hits) {
  if (!client) return FF_INVALID_ARGUMENT;
  try {
    if (!level_id || !ValidFrame(frame) || (count > 0 && (!rays || !hits))) {
      return Fail(client, FF_INVALID_ARGUMENT, "level_id, frame, rays or hits invalid");
    }
    std::vector<footfall::Ray> in(count);
    for (size_t i = 0; i < count; ++i) {
      in[i].origin = FromC(rays[i].origin);
      in[i].direction = FromC(rays[i].direction);
      in[i].max_distance_m = rays[i].max_distance;
      in[i].layer_mask = rays[i].layer_mask;
    }
    auto result = client->client->Raycast(level_id, in, FromC(frame));
    if (result.ok()) {
      for (size_t i = 0; i < count && i < result->hits.size(); ++i) {
        const footfall::RayHit& h = result->hits[i];
        hits[i] = {h.hit, h.distance_m, ToC(h.point), ToC(h.normal), h.layer, h.triangle_index};
      }
    }
    return Report(client, result.status());
  } catch (...) {
    return Fail(client, FF_INTERNAL, "internal error (out of memory?)");
  }
}

void ff_session_options_init(ff_session_options* options) {
  if (!options) return;
  const footfall::SessionOptions d;
  options->level_id = nullptr;
  options->frame = FF_FRAME_CANONICAL;
  options->settings = nullptr;
  options->packed_min_characters = d.packed_min_characters;
  options->fade_time_ms = static_cast<int32_t>(d.fade_time.count());
  options->stale_after_ms = static_cast<int32_t>(d.stale_after.count());
  options->reconnect_min_ms = static_cast<int32_t>(d.reconnect_min.count());
  options->reconnect_max_ms = static_cast<int32_t>(d.reconnect_max.count());
  options->stall_timeout_ms = static_cast<int32_t>(d.stall_timeout.count());
}

ff_status ff_session_open(ff_client* client, const ff_session_options* options, ff_session** out) {
  if (!client) return FF_INVALID_ARGUMENT;
  try {
    if (!out) return Fail(client, FF_INVALID_ARGUMENT, "out must not be NULL");
    *out = nullptr;
    ff_session_options o;
    ff_session_options_init(&o);
    if (options) o = *options;
    if (!ValidFrame(o.frame)) return Fail(client, FF_INVALID_ARGUMENT, "unknown frame");
    std::string error;
    if (o.settings && !CheckSettings(*o.settings, "options.settings.", -1, &error)) {
      return Fail(client, FF_INVALID_ARGUMENT, std::move(error));
    }
    footfall::SessionOptions so;
    so.level_id = o.level_id ? o.level_id : "";
    so.frame = FromC(o.frame);
    if (o.settings) so.settings = FromC(*o.settings);
    so.packed_min_characters = o.packed_min_characters;
    so.fade_time = std::chrono::milliseconds(o.fade_time_ms);
    so.stale_after = std::chrono::milliseconds(o.stale_after_ms);
    so.reconnect_min = std::chrono::milliseconds(o.reconnect_min_ms);
    so.reconnect_max = std::chrono::milliseconds(o.reconnect_max_ms);
    so.stall_timeout = std::chrono::milliseconds(o.stall_timeout_ms);
    auto session = client->client->OpenSession(so);
    if (!session.ok()) return Report(client, session.status());
    auto handle = std::make_unique<ff_session>();
    handle->session = std::move(*session);
    *out = handle.release();
    return Report(client, footfall::Status::Ok());
  } catch (...) {
    return Fail(client, FF_INTERNAL, "internal error (out of memory?)");
  }
}

void ff_session_close(ff_session* session) { delete session; }

const char* ff_session_error_message(const ff_session* session) {
  if (!session) return "session is NULL";
  std::lock_guard lock(session->error_mutex);
  return session->error.c_str();
}

ff_status ff_session_submit(ff_session* session, const ff_frame_header* header,
                            const ff_character_pose* characters, size_t character_count,
                            const ff_foot_pose* feet, size_t foot_count, uint64_t* frame_id) {
  if (!session) return FF_INVALID_ARGUMENT;
  try {
    std::lock_guard lock(session->submit_mutex);
    std::string error;
    if (!BuildFrame(header, characters, character_count, feet, foot_count, &session->submit_frame,
                    &error)) {
      return Fail(session, FF_INVALID_ARGUMENT, std::move(error));
    }
    TakeParts(session, &session->submit_frame);
    const uint64_t id = session->session->Submit(session->submit_frame);
    if (frame_id) *frame_id = id;
    return FF_OK;
  } catch (...) {
    return FF_INTERNAL;
  }
}

ff_status ff_session_latest(ff_session* session, ff_correction_info* info,
                            ff_character_correction* characters, size_t character_capacity,
                            ff_foot_correction* feet, size_t foot_capacity) {
  if (!session) return FF_INVALID_ARGUMENT;
  try {
    std::lock_guard lock(session->answer_mutex);
    const footfall::LatestStatus s = session->session->Latest(&session->answer);
    if (info) std::memset(info, 0, sizeof(*info));
    WriteAnswer(session->answer, info, characters, character_capacity, feet, foot_capacity);
    if (info) {
      info->available = s.available;
      info->age_s = s.age_s;
      info->weight_scale = s.weight_scale;
      info->connected = s.connected;
    }
    return FF_OK;
  } catch (...) {
    return FF_INTERNAL;
  }
}

ff_status ff_session_correct(ff_session* session, const ff_frame_header* header,
                             const ff_character_pose* characters, size_t character_count,
                             const ff_foot_pose* feet, size_t foot_count, int32_t timeout_ms,
                             ff_correction_info* info, ff_character_correction* out_characters,
                             size_t character_capacity, ff_foot_correction* out_feet,
                             size_t foot_capacity) {
  if (!session) return FF_INVALID_ARGUMENT;
  try {
    std::lock_guard lock(session->correct_mutex);
    std::string error;
    if (!BuildFrame(header, characters, character_count, feet, foot_count, &session->correct_frame,
                    &error)) {
      return Fail(session, FF_INVALID_ARGUMENT, std::move(error));
    }
    TakeParts(session, &session->correct_frame);
    footfall::CorrectionFrame& answer = session->correct_answer;
    const footfall::Status status = session->session->Correct(
        session->correct_frame, std::chrono::milliseconds(std::max<int32_t>(timeout_ms, 0)),
        &answer);
    if (info) std::memset(info, 0, sizeof(*info));
    // Answered: OK, or a whole-frame error that came with an answer.
    const bool answered = status.ok() || !answer.error.empty();
    if (!answered) answer = footfall::CorrectionFrame{};
    WriteAnswer(answer, info, out_characters, character_capacity, out_feet, foot_capacity);
    if (info && answered) {
      info->available = 1;
      info->weight_scale = 1.0f;
      info->connected = 1;
    }
    {
      std::lock_guard answer_lock(session->answer_mutex);
      session->answer = answer;
    }
    return Fail(session, ToC(status.code()), status.ok() ? std::string() : status.message());
  } catch (...) {
    return FF_INTERNAL;
  }
}

ff_status ff_session_set_parts(ff_session* session, const ff_part_transform* parts, size_t count) {
  if (!session || (!parts && count > 0)) return FF_INVALID_ARGUMENT;
  try {
    std::lock_guard lock(session->parts_mutex);
    session->parts.resize(count);
    for (size_t i = 0; i < count; ++i) {
      const ff_part_transform& in = parts[i];
      footfall::PartTransform& out = session->parts[i];
      out.part_id = in.part_id;
      out.position = FromC(in.position);
      out.rotation = FromC(in.rotation);
      out.velocity = in.has_velocity ? std::optional(FromC(in.velocity)) : std::nullopt;
      out.angular_velocity =
          in.has_angular_velocity ? std::optional(FromC(in.angular_velocity)) : std::nullopt;
    }
    return FF_OK;
  } catch (...) {
    return FF_INTERNAL;
  }
}

ff_status ff_session_ground_motion(ff_session* session, size_t foot_index, uint32_t* part_id,
                                   ff_vec3* velocity) {
  if (!session) return FF_INVALID_ARGUMENT;
  std::lock_guard lock(session->answer_mutex);
  size_t index = foot_index;
  for (const footfall::CharacterCorrection& c : session->answer.characters) {
    if (index < c.feet.size()) {
      if (part_id) *part_id = c.feet[index].ground_part_id;
      if (velocity) *velocity = ToC(c.feet[index].ground_velocity);
      return FF_OK;
    }
    index -= c.feet.size();
  }
  return FF_OUT_OF_RANGE;
}

size_t ff_session_character_error(ff_session* session, size_t index, char* buffer, size_t size) {
  if (!session) return 0;
  std::lock_guard lock(session->answer_mutex);
  if (index >= session->answer.characters.size()) {
    CopyString("", buffer, size);
    return 0;
  }
  const std::string& error = session->answer.characters[index].error;
  CopyString(error, buffer, size);
  return error.size();
}

ff_status ff_session_get_stats(ff_session* session, ff_session_stats* stats) {
  if (!session || !stats) return FF_INVALID_ARGUMENT;
  const footfall::SessionStats s = session->session->Stats();
  stats->frames_submitted = s.frames_submitted;
  stats->frames_sent = s.frames_sent;
  stats->frames_answered = s.frames_answered;
  stats->frames_skipped_local = s.frames_skipped_local;
  stats->frames_skipped_server = s.frames_skipped_server;
  stats->frames_lost = s.frames_lost;
  stats->frame_errors = s.frame_errors;
  stats->reconnects = s.reconnects;
  stats->connected = s.connected;
  stats->rtt_p50_ms = s.rtt_p50_ms;
  stats->rtt_p99_ms = s.rtt_p99_ms;
  return FF_OK;
}

}  // extern "C"

#include "client/src/proto_convert.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>

namespace footfall::client {
namespace {

constexpr size_t kRootFloats = 10;  // packed: position xyz, rotation xyzw, velocity xyz
constexpr size_t kFootFloats = 11;  // packed: ankle xyz, rotation xyzw, toe xyz, weight
constexpr size_t kFootAnswerFloats =
    15;  // packed answer: ik xyz, ik xyzw, 2 weights, point, normal
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

void Set(const Vec3& v, pb::Vec3* out) {
  out->set_x(v.x);
  out->set_y(v.y);
  out->set_z(v.z);
}
void Set(const Quat& q, pb::Quat* out) {
  out->set_x(q.x);
  out->set_y(q.y);
  out->set_z(q.z);
  out->set_w(q.w);
}
Vec3 Get(const pb::Vec3& v) { return {v.x(), v.y(), v.z()}; }
Quat Get(const pb::Quat& q) { return {q.x(), q.y(), q.z(), q.w()}; }

// Engine frame <-> canonical, one value at a time.
struct Frame {
  EngineFrame f;
  Vec3 Pos(const Vec3& p) const { return PositionToCanonical(f, p); }
  Vec3 Dir(const Vec3& d) const { return DirectionToCanonical(f, d); }
  Quat Ori(const Quat& q) const { return OrientationToCanonical(f, q); }
  Vec3 PosBack(const Vec3& p) const { return PositionFromCanonical(f, p); }
  Vec3 DirBack(const Vec3& d) const { return DirectionFromCanonical(f, d); }
  Quat OriBack(const Quat& q) const { return OrientationFromCanonical(f, q); }
  float LenBack(float l) const { return LengthFromCanonical(f, l); }
};

pb::Algorithm AlgorithmToProto(Algorithm a) {
  switch (a) {
    case Algorithm::kAnkle:
      return pb::ALGORITHM_ANKLE;
    case Algorithm::kToes:
      return pb::ALGORITHM_TOES;
    case Algorithm::kUnspecified:
      break;
  }
  return pb::ALGORITHM_UNSPECIFIED;
}
Algorithm AlgorithmFromProto(pb::Algorithm a) {
  switch (a) {
    case pb::ALGORITHM_ANKLE:
      return Algorithm::kAnkle;
    case pb::ALGORITHM_TOES:
      return Algorithm::kToes;
    default:
      return Algorithm::kUnspecified;
  }
}
SurfaceClass SurfaceFromProto(pb::SurfaceClass s) {
  switch (s) {
    case pb::SURFACE_CLASS_FLAT:
      return SurfaceClass::kFlat;
    case pb::SURFACE_CLASS_SLOPE:
      return SurfaceClass::kSlope;
    case pb::SURFACE_CLASS_STAIRS:
      return SurfaceClass::kStairs;
    default:
      return SurfaceClass::kUnspecified;
  }
}

void EncodeNested(const PoseFrame& frame, const Frame& f, pb::PoseFrame* out) {
  for (const CharacterPose& c : frame.characters) {
    pb::CharacterPose* pc = out->add_characters();  // reuses cleared elements
    pc->set_character_id(c.character_id);
    Set(f.Pos(c.root_position), pc->mutable_root_position());
    Set(f.Ori(c.root_rotation), pc->mutable_root_rotation());
    Set(f.Pos(c.root_velocity), pc->mutable_root_velocity());
    for (const FootPose& foot : c.feet) {
      pb::FootPose* pf = pc->add_feet();
      Set(f.Pos(foot.ankle_position), pf->mutable_ankle_position());
      Set(f.Ori(foot.ankle_rotation), pf->mutable_ankle_rotation());
      if (foot.toe_position) Set(f.Pos(*foot.toe_position), pf->mutable_toe_position());
      if (foot.contact_weight) pf->set_contact_weight(*foot.contact_weight);
      if (foot.hip_position) Set(f.Pos(*foot.hip_position), pf->mutable_hip_position());
      if (foot.leg_length_m) pf->set_leg_length_m(*foot.leg_length_m);
    }
    if (c.settings) ToProto(*c.settings, pc->mutable_settings());
  }
}

void EncodePacked(const PoseFrame& frame, const Frame& f, pb::PoseFrame* out) {
  pb::PackedPoses* p = out->mutable_packed();
  const size_t n = frame.characters.size();
  size_t total_feet = 0;
  for (const CharacterPose& c : frame.characters) total_feet += c.feet.size();
  p->mutable_character_ids()->Resize(static_cast<int>(n), 0);
  p->mutable_feet_counts()->Resize(static_cast<int>(n), 0);
  p->mutable_roots()->Resize(static_cast<int>(n * kRootFloats), 0.0f);
  p->mutable_feet()->Resize(static_cast<int>(total_feet * kFootFloats), 0.0f);
  uint64_t* ids = p->mutable_character_ids()->mutable_data();
  uint32_t* counts = p->mutable_feet_counts()->mutable_data();
  float* roots = p->mutable_roots()->mutable_data();
  float* feet = p->mutable_feet()->mutable_data();
  // Hips and leg lengths travel only when some foot has them (NaN for the others).
  bool any_hip = false, any_leg = false;
  for (const CharacterPose& c : frame.characters) {
    for (const FootPose& foot : c.feet) {
      any_hip = any_hip || foot.hip_position.has_value();
      any_leg = any_leg || foot.leg_length_m.has_value();
    }
  }
  p->mutable_hip_positions()->Resize(any_hip ? static_cast<int>(3 * total_feet) : 0, kNaN);
  p->mutable_leg_lengths_m()->Resize(any_leg ? static_cast<int>(total_feet) : 0, kNaN);
  float* hips = p->mutable_hip_positions()->mutable_data();
  float* legs = p->mutable_leg_lengths_m()->mutable_data();
  size_t foot_index = 0;
  for (size_t i = 0; i < n; ++i) {
    const CharacterPose& c = frame.characters[i];
    ids[i] = c.character_id;
    counts[i] = static_cast<uint32_t>(c.feet.size());
    const Vec3 pos = f.Pos(c.root_position);
    const Quat rot = f.Ori(c.root_rotation);
    const Vec3 vel = f.Pos(c.root_velocity);
    float* r = roots + i * kRootFloats;
    r[0] = pos.x, r[1] = pos.y, r[2] = pos.z;
    r[3] = rot.x, r[4] = rot.y, r[5] = rot.z, r[6] = rot.w;
    r[7] = vel.x, r[8] = vel.y, r[9] = vel.z;
    for (const FootPose& foot : c.feet) {
      const Vec3 ankle = f.Pos(foot.ankle_position);
      const Quat q = f.Ori(foot.ankle_rotation);
      feet[0] = ankle.x, feet[1] = ankle.y, feet[2] = ankle.z;
      feet[3] = q.x, feet[4] = q.y, feet[5] = q.z, feet[6] = q.w;
      if (foot.toe_position) {
        const Vec3 toe = f.Pos(*foot.toe_position);
        feet[7] = toe.x, feet[8] = toe.y, feet[9] = toe.z;
      } else {
        feet[7] = feet[8] = feet[9] = kNaN;
      }
      feet[10] = foot.contact_weight ? *foot.contact_weight : kNaN;
      feet += kFootFloats;
      if (any_hip) {
        const Vec3 h = foot.hip_position ? f.Pos(*foot.hip_position) : Vec3{kNaN, kNaN, kNaN};
        hips[3 * foot_index] = h.x, hips[3 * foot_index + 1] = h.y, hips[3 * foot_index + 2] = h.z;
      }
      if (any_leg) legs[foot_index] = foot.leg_length_m ? *foot.leg_length_m : kNaN;
      ++foot_index;
    }
  }
}

void DecodeFoot(const pb::FootCorrection& in, const Frame& f, FootCorrection* out) {
  out->ik_position = f.PosBack(Get(in.ik_position()));
  out->ik_rotation = f.OriBack(Get(in.ik_rotation()));
  out->position_weight = in.position_weight();
  out->rotation_weight = in.rotation_weight();
  out->grounded = in.grounded();
  out->ground_point = f.PosBack(Get(in.ground_point()));
  out->ground_normal = f.DirBack(Get(in.ground_normal()));
  out->ground_layer = in.ground_layer();
  out->locked = in.locked();
  out->contact_weight = in.contact_weight();
  out->plant_predicted = in.plant_predicted();
  out->plant_point = f.PosBack(Get(in.plant_point()));
  out->plant_normal = f.DirBack(Get(in.plant_normal()));
  out->plant_time_s = in.plant_time_s();
  out->ground_part_id = in.ground_part_id();
  out->ground_velocity = f.PosBack(Get(in.ground_velocity()));  // a velocity: like a position
}

void DecodeGround(const pb::GroundProbe& in, const Frame& f, GroundProbe* out) {
  out->grounded = in.grounded();
  out->ground_height_m = f.LenBack(in.ground_height_m());
  out->ground_normal = f.DirBack(Get(in.ground_normal()));
  out->surface = SurfaceFromProto(in.surface());
  out->slope_deg = in.slope_deg();
  out->step_ahead = in.step_ahead();
  out->step_height_m = f.LenBack(in.step_height_m());
  out->step_climbable = in.step_climbable();
  out->ground_layer = in.ground_layer();
}

void DecodeNested(const pb::CorrectionFrame& in, const Frame& f, CorrectionFrame* out) {
  out->characters.resize(static_cast<size_t>(in.characters_size()));
  for (int i = 0; i < in.characters_size(); ++i) {
    const pb::CharacterCorrection& c = in.characters(i);
    CharacterCorrection& o = out->characters[static_cast<size_t>(i)];
    o.character_id = c.character_id();
    o.pelvis_offset = f.PosBack(Get(c.pelvis_offset()));
    o.error = c.error();
    DecodeGround(c.ground(), f, &o.ground);
    o.feet.resize(static_cast<size_t>(c.feet_size()));
    for (int k = 0; k < c.feet_size(); ++k) DecodeFoot(c.feet(k), f, &o.feet[k]);
  }
}

Status DecodePacked(const pb::PackedCorrections& p, const Frame& f,
                    std::span<const uint32_t> feet_counts, CorrectionFrame* out) {
  const size_t n = static_cast<size_t>(p.character_ids_size());
  size_t total_feet = 0;
  for (uint32_t count : feet_counts) total_feet += count;
  const auto has = [](int size, size_t want) { return static_cast<size_t>(size) == want; };
  if (feet_counts.size() != n || !has(p.pelvis_offsets_size(), n * 3) ||
      !has(p.feet_size(), total_feet * kFootAnswerFloats) ||
      !has(p.foot_flags_size(), total_feet)) {
    out->characters.clear();
    return {StatusCode::kDataLoss,
            fmt::format("packed answer with {} characters and {} foot floats does not fit the "
                        "request's {} characters and {} feet",
                        n, p.feet_size(), feet_counts.size(), total_feet)};
  }
  const bool has_contact = has(p.contact_weight_size(), total_feet);
  const bool has_plant = has(p.plant_size(), total_feet * 4);
  const bool has_ground = has(p.ground_height_m_size(), n) && has(p.slope_deg_size(), n) &&
                          has(p.step_height_m_size(), n) && has(p.ground_flags_size(), n);
  out->characters.resize(n);
  size_t foot = 0;
  for (size_t i = 0; i < n; ++i) {
    CharacterCorrection& o = out->characters[i];
    const int ii = static_cast<int>(i);
    o.character_id = p.character_ids(ii);
    const float* pelvis = p.pelvis_offsets().data() + i * 3;
    o.pelvis_offset = f.PosBack({pelvis[0], pelvis[1], pelvis[2]});
    const auto error = p.errors().find(static_cast<uint32_t>(i));
    o.error = error != p.errors().end() ? error->second : std::string();
    o.ground = GroundProbe{};
    if (has_ground) {
      const uint32_t flags = p.ground_flags(ii);
      o.ground.grounded = flags & 1u;
      o.ground.step_ahead = flags & 2u;
      o.ground.step_climbable = flags & 4u;
      o.ground.surface = SurfaceFromProto(static_cast<pb::SurfaceClass>((flags >> 8) & 0xFFu));
      o.ground.ground_layer = (flags >> 16) & 0xFFu;
      o.ground.ground_height_m = f.LenBack(p.ground_height_m(ii));
      o.ground.slope_deg = p.slope_deg(ii);
      o.ground.step_height_m = f.LenBack(p.step_height_m(ii));
    }
    // An errored character keeps its slots in the packed arrays (zeros); nested answers give it
    // no feet, and so does this.
    const uint32_t count = o.error.empty() ? feet_counts[i] : 0u;
    o.feet.resize(count);
    for (uint32_t k = 0; k < count; ++k) {
      const float* a = p.feet().data() + (foot + k) * kFootAnswerFloats;
      const uint32_t flags = p.foot_flags(static_cast<int>(foot + k));
      FootCorrection& fc = o.feet[k];
      fc.ik_position = f.PosBack({a[0], a[1], a[2]});
      fc.ik_rotation = f.OriBack({a[3], a[4], a[5], a[6]});
      fc.position_weight = a[7];
      fc.rotation_weight = a[8];
      fc.ground_point = f.PosBack({a[9], a[10], a[11]});
      fc.ground_normal = f.DirBack({a[12], a[13], a[14]});
      fc.grounded = flags & 1u;
      fc.locked = flags & 2u;
      fc.plant_predicted = flags & 4u;
      fc.ground_layer = (flags >> 8) & 0xFFu;
      fc.contact_weight = has_contact ? p.contact_weight(static_cast<int>(foot + k)) : 0.0f;
      fc.plant_normal = Vec3{};
      if (has_plant) {
        const float* pl = p.plant().data() + (foot + k) * 4;
        fc.plant_point = f.PosBack({pl[0], pl[1], pl[2]});
        fc.plant_time_s = pl[3];
      } else {
        fc.plant_point = Vec3{};
        fc.plant_time_s = 0.0f;
      }
      const int fi = static_cast<int>(foot + k);
      if (p.ground_part_ids_size() > fi && p.ground_velocities_size() >= 3 * (fi + 1)) {
        fc.ground_part_id = p.ground_part_ids(fi);
        const float* v = p.ground_velocities().data() + 3 * fi;
        fc.ground_velocity = f.PosBack({v[0], v[1], v[2]});
      } else {
        fc.ground_part_id = 0;
        fc.ground_velocity = Vec3{};
      }
    }
    foot += feet_counts[i];
  }
  return Status::Ok();
}

}  // namespace

// The optional fields of SolverSettings, one per line (clang-format does not settle on it).
// clang-format off
#define FOOTFALL_SETTINGS_FIELDS(X) \
  X(foot_height_m) \
  X(toe_height_m) \
  X(ray_start_above_m) \
  X(ray_length_below_m) \
  X(ik_layer_mask) \
  X(foot_lock) \
  X(body_layer_mask) \
  X(probe_count) \
  X(probe_heel_offset_m) \
  X(probe_ball_offset_m) \
  X(probe_side_offset_m) \
  X(max_foot_angle_deg) \
  X(smoothing_hz) \
  X(lock_release_distance_m) \
  X(lock_blend_time_s) \
  X(pelvis) \
  X(pelvis_max_offset_m) \
  X(pelvis_max_speed_mps) \
  X(step_min_height_m) \
  X(step_max_height_m) \
  X(plant_prediction) \
  X(contact_height_m) \
  X(contact_release_height_m) \
  X(contact_speed_mps) \
  X(contact_release_speed_mps) \
  X(capsule_radius_m) \
  X(step_look_ahead_s) \
  X(leg_length_m) \
  X(planted_max_speed_mps)
// clang-format on

void ToProto(const SolverSettings& s, pb::SolverSettings* out) {
  out->Clear();
  if (s.algorithm) out->set_algorithm(AlgorithmToProto(*s.algorithm));
#define FOOTFALL_TO(field) \
  if (s.field) out->set_##field(*s.field);
  FOOTFALL_SETTINGS_FIELDS(FOOTFALL_TO)
#undef FOOTFALL_TO
}

void FromProto(const pb::SolverSettings& in, SolverSettings* out) {
  *out = SolverSettings{};
  if (in.has_algorithm()) out->algorithm = AlgorithmFromProto(in.algorithm());
#define FOOTFALL_FROM(field) \
  if (in.has_##field()) out->field = in.field();
  FOOTFALL_SETTINGS_FIELDS(FOOTFALL_FROM)
#undef FOOTFALL_FROM
}

bool HasCharacterSettings(const PoseFrame& frame) {
  for (const CharacterPose& c : frame.characters) {
    if (c.settings) return true;
  }
  return false;
}

void EncodeParts(const std::vector<PartTransform>& parts, EngineFrame engine_frame,
                 google::protobuf::RepeatedPtrField<pb::PartTransform>* out) {
  const Frame f{engine_frame};
  out->Clear();
  for (const PartTransform& part : parts) {
    pb::PartTransform* pp = out->Add();
    pp->set_part_id(part.part_id);
    Set(f.Pos(part.position), pp->mutable_position());
    // A part's rotation is an operator on its (converted) mesh, not a model orientation.
    Set(RotationToCanonical(engine_frame, part.rotation), pp->mutable_rotation());
    if (part.velocity) Set(f.Pos(*part.velocity), pp->mutable_velocity());
    if (part.angular_velocity) {
      Set(AngularVelocityToCanonical(engine_frame, *part.angular_velocity),
          pp->mutable_angular_velocity());
    }
  }
}

void EncodePoseFrame(const PoseFrame& frame, EngineFrame engine_frame, bool packed,
                     pb::PoseFrame* out) {
  out->clear_characters();  // keeps the cleared messages for reuse
  out->set_level_id(frame.level_id);
  out->set_frame_id(frame.frame_id);
  out->set_time_s(frame.time_s);
  if (frame.settings) {
    ToProto(*frame.settings, out->mutable_settings());
  } else {
    out->clear_settings();
  }
  const Frame f{engine_frame};
  EncodeParts(frame.parts, engine_frame, out->mutable_parts());
  if (packed) {
    EncodePacked(frame, f, out);
  } else {
    out->clear_packed();
    EncodeNested(frame, f, out);
  }
}

Status DecodeCorrectionFrame(const pb::CorrectionFrame& in, EngineFrame engine_frame,
                             std::span<const uint32_t> feet_counts, CorrectionFrame* out) {
  out->frame_id = in.frame_id();
  out->level_version = in.level_version();
  out->server_time_us = in.server_time_us();
  out->skipped_frames = in.skipped_frames();
  out->error = in.error();
  out->error_code = in.error_code();
  const Frame f{engine_frame};
  if (in.has_packed()) return DecodePacked(in.packed(), f, feet_counts, out);
  DecodeNested(in, f, out);
  return Status::Ok();
}

void FromProto(const pb::LevelInfo& in, LevelInfo* out) {
  out->level_id = in.level_id();
  out->version = in.version();
  out->triangle_count = in.triangle_count();
  out->vertex_count = in.vertex_count();
  out->bounds_min = Get(in.bounds_min());
  out->bounds_max = Get(in.bounds_max());
  out->memory_bytes = in.memory_bytes();
  out->build_ms = in.build_ms();
  out->layer_triangle_counts.assign(in.layer_triangle_counts().begin(),
                                    in.layer_triangle_counts().end());
  out->part_ids.assign(in.part_ids().begin(), in.part_ids().end());
}

void ToProto(const std::vector<LayerRule>& rules,
             google::protobuf::RepeatedPtrField<pb::LayerRule>* out) {
  out->Clear();
  for (const LayerRule& rule : rules) {
    pb::LayerRule* r = out->Add();
    r->set_pattern(rule.pattern);
    r->set_layer(rule.layer);
  }
}

void ToProto(const LoadLevelRequest& request, pb::LoadLevelRequest* out) {
  out->set_level_id(request.level_id);
  out->set_path(request.path);
  ToProto(request.layer_rules, out->mutable_layer_rules());
}

void ToProto(const Ray& ray, EngineFrame engine_frame, pb::Ray* out) {
  Set(PositionToCanonical(engine_frame, ray.origin), out->mutable_origin());
  Set(DirectionToCanonical(engine_frame, ray.direction), out->mutable_direction());
  out->set_max_distance_m(LengthToCanonical(engine_frame, ray.max_distance_m));
  if (ray.layer_mask) {
    out->set_layer_mask(*ray.layer_mask);
  } else {
    out->clear_layer_mask();
  }
}

void FromProto(const pb::RayHit& hit, EngineFrame engine_frame, RayHit* out) {
  out->hit = hit.hit();
  out->distance_m = LengthFromCanonical(engine_frame, hit.distance_m());
  out->point = PositionFromCanonical(engine_frame, Get(hit.point()));
  out->normal = DirectionFromCanonical(engine_frame, Get(hit.normal()));
  out->layer = hit.layer();
  out->triangle_index = hit.triangle_index();
  out->part_id = hit.part_id();
}

Status ValidateMesh(const Mesh& mesh, size_t mesh_index) {
  if (mesh.positions.size() % 3 != 0) {
    return {StatusCode::kInvalidArgument,
            fmt::format("meshes[{}].positions has {} floats (not a multiple of 3)", mesh_index,
                        mesh.positions.size())};
  }
  if (mesh.indices.size() % 3 != 0) {
    return {StatusCode::kInvalidArgument,
            fmt::format("meshes[{}].indices has {} entries (not a multiple of 3)", mesh_index,
                        mesh.indices.size())};
  }
  if (mesh.layer && *mesh.layer > 31) {
    return {
        StatusCode::kInvalidArgument,
        fmt::format("meshes[{}].layer is {} (must be within [0, 31])", mesh_index, *mesh.layer)};
  }
  const size_t vertices = mesh.positions.size() / 3;
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    if (!std::isfinite(mesh.positions[i])) {
      return {StatusCode::kInvalidArgument,
              fmt::format("meshes[{}].positions[{}] is {}", mesh_index, i, mesh.positions[i])};
    }
  }
  for (size_t i = 0; i < mesh.indices.size(); ++i) {
    if (mesh.indices[i] >= vertices) {
      return {StatusCode::kInvalidArgument,
              fmt::format("meshes[{}].indices[{}] is {} (beyond {} vertices)", mesh_index, i,
                          mesh.indices[i], vertices)};
    }
  }
  return Status::Ok();
}

void EncodeMeshChunk(const Mesh& mesh, size_t first_triangle, size_t triangle_count,
                     EngineFrame engine_frame, std::vector<uint32_t>* remap, pb::MeshChunk* out) {
  constexpr uint32_t kUnused = std::numeric_limits<uint32_t>::max();
  out->Clear();
  out->set_name(mesh.name);
  if (mesh.layer) out->set_layer(*mesh.layer);
  out->set_part_id(mesh.part_id);
  const bool mirrored = IsMirrored(engine_frame);
  out->mutable_indices()->Reserve(static_cast<int>(triangle_count * 3));
  uint32_t next = 0;
  for (size_t t = first_triangle; t < first_triangle + triangle_count; ++t) {
    // A mirror reverses the winding: swapping the last two corners restores it.
    const uint32_t corners[3] = {mesh.indices[t * 3], mesh.indices[t * 3 + (mirrored ? 2 : 1)],
                                 mesh.indices[t * 3 + (mirrored ? 1 : 2)]};
    for (uint32_t v : corners) {
      uint32_t& local = (*remap)[v];
      if (local == kUnused) {
        local = next++;
        const Vec3 p = PositionToCanonical(
            engine_frame,
            {mesh.positions[v * 3], mesh.positions[v * 3 + 1], mesh.positions[v * 3 + 2]});
        out->add_positions(p.x);
        out->add_positions(p.y);
        out->add_positions(p.z);
      }
      out->add_indices(local);
    }
  }
  for (size_t t = first_triangle * 3; t < (first_triangle + triangle_count) * 3; ++t) {
    (*remap)[mesh.indices[t]] = kUnused;
  }
}

}  // namespace footfall::client

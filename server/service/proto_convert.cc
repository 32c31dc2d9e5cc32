#include "server/service/proto_convert.h"

#include <fmt/format.h>

#include <cmath>
#include <glm/geometric.hpp>
#include <limits>

namespace footfall::service {
namespace {

constexpr float kDefaultRayLengthM = 1000.0f;
constexpr size_t kRootFloats = 10;        // packed: position xyz, rotation xyzw, velocity xyz
constexpr float kMaxLegLength_m = 3.0f;   // FootPose.leg_length_m, like SolverSettings'
constexpr size_t kFootFloats = 11;        // packed: ankle xyz, rotation xyzw, toe xyz, weight
constexpr size_t kFootAnswerFloats = 15;  // packed answer floats per foot (API.md)

std::string Describe(float value) {
  if (std::isnan(value)) return "NaN";
  if (std::isinf(value)) return value > 0 ? "+Inf" : "-Inf";
  return fmt::format("{}", value);
}

// Checks one finite, bounded vector; returns an empty string when fine.
std::string CheckVec(const glm::vec3& v, float bound, const std::string& name) {
  static constexpr const char* kAxis[3] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(v[i])) return fmt::format("{}.{} is {}", name, kAxis[i], Describe(v[i]));
    if (std::fabs(v[i]) > bound) {
      return fmt::format("{}.{} is {} (beyond the limit of {})", name, kAxis[i], v[i], bound);
    }
  }
  return {};
}

std::string CheckQuat(const glm::quat& q, float tolerance, const std::string& name) {
  const float c[4] = {q.x, q.y, q.z, q.w};
  static constexpr const char* kAxis[4] = {"x", "y", "z", "w"};
  for (int i = 0; i < 4; ++i) {
    if (!std::isfinite(c[i])) return fmt::format("{}.{} is {}", name, kAxis[i], Describe(c[i]));
  }
  const float length = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  if (std::fabs(length - 1.0f) > tolerance) {
    return fmt::format("{} is not a unit quaternion (length {})", name, length);
  }
  return {};
}

// The rules of CheckVec / CheckQuat without building any message (the common, valid case).
bool VecIsValid(const glm::vec3& v, float bound) {
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(v[i]) || std::fabs(v[i]) > bound) return false;
  }
  return true;
}

bool QuatIsValid(const glm::quat& q, float tolerance) {
  if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z) || !std::isfinite(q.w)) {
    return false;
  }
  const float length = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  return !(std::fabs(length - 1.0f) > tolerance);
}

// True when CheckCharacter would find nothing. Formatting the field names of every character
// and foot cost about 370 ns per foot (footfall-bench codec), more than the decode itself, so
// names are only built for a character that fails.
bool CharacterIsValid(const DecodedCharacter& c, const Limits& limits) {
  if (c.foot_count > limits.max_feet_per_character) return false;
  if (!VecIsValid(c.input.root_position, limits.max_coordinate_m) ||
      !QuatIsValid(c.input.root_rotation, limits.quaternion_tolerance) ||
      !VecIsValid(c.input.root_velocity_mps, limits.max_speed_mps)) {
    return false;
  }
  for (const core::FootInput& foot : c.input.feet) {
    if (!VecIsValid(foot.ankle_position, limits.max_coordinate_m) ||
        !QuatIsValid(foot.ankle_rotation, limits.quaternion_tolerance)) {
      return false;
    }
    if (foot.toe_position && !VecIsValid(*foot.toe_position, limits.max_coordinate_m)) {
      return false;
    }
    if (foot.contact_weight && !(*foot.contact_weight >= 0.0f && *foot.contact_weight <= 1.0f)) {
      return false;
    }
    if (foot.hip_position && !VecIsValid(*foot.hip_position, limits.max_coordinate_m)) {
      return false;
    }
    if (foot.leg_length_m &&
        !(*foot.leg_length_m > 0.0f && *foot.leg_length_m <= kMaxLegLength_m)) {
      return false;
    }
  }
  return true;
}

// Validates one decoded character; returns the first problem or an empty string.
std::string CheckCharacter(const DecodedCharacter& c, size_t index, const Limits& limits) {
  if (CharacterIsValid(c, limits)) return {};
  const std::string prefix = fmt::format("characters[{}]", index);
  if (c.foot_count > limits.max_feet_per_character) {
    return fmt::format("{}.feet has {} feet (limit {})", prefix, c.foot_count,
                       limits.max_feet_per_character);
  }
  std::string e =
      CheckVec(c.input.root_position, limits.max_coordinate_m, prefix + ".root_position");
  if (e.empty())
    e = CheckQuat(c.input.root_rotation, limits.quaternion_tolerance, prefix + ".root_rotation");
  if (e.empty())
    e = CheckVec(c.input.root_velocity_mps, limits.max_speed_mps, prefix + ".root_velocity");
  for (size_t f = 0; e.empty() && f < c.input.feet.size(); ++f) {
    const core::FootInput& foot = c.input.feet[f];
    const std::string fp = fmt::format("{}.feet[{}]", prefix, f);
    e = CheckVec(foot.ankle_position, limits.max_coordinate_m, fp + ".ankle_position");
    if (e.empty())
      e = CheckQuat(foot.ankle_rotation, limits.quaternion_tolerance, fp + ".ankle_rotation");
    if (e.empty() && foot.toe_position) {
      e = CheckVec(*foot.toe_position, limits.max_coordinate_m, fp + ".toe_position");
    }
    if (e.empty() && foot.contact_weight) {
      const float w = *foot.contact_weight;
      if (!(w >= 0.0f && w <= 1.0f)) {
        e = fmt::format("{}.contact_weight is {} (must be within [0, 1])", fp, Describe(w));
      }
    }
    if (e.empty() && foot.hip_position) {
      e = CheckVec(*foot.hip_position, limits.max_coordinate_m, fp + ".hip_position");
    }
    if (e.empty() && foot.leg_length_m) {
      const float l = *foot.leg_length_m;
      if (!(l > 0.0f && l <= kMaxLegLength_m)) {
        e = fmt::format("{}.leg_length_m is {} (must be within (0, {}])", fp, Describe(l),
                        kMaxLegLength_m);
      }
    }
  }
  return e;
}

// Normalizes the rotation so that a quaternion within tolerance solves exactly.
glm::quat Normalized(const glm::quat& q) {
  const float length = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  return length > 0.0f ? q / length : q;
}

void DecodeNested(const pb::PoseFrame& frame, DecodedFrame* d) {
  size_t total_feet = 0;
  for (const pb::CharacterPose& c : frame.characters()) total_feet += c.feet_size();
  d->feet.resize(total_feet);
  d->characters.resize(frame.characters_size());
  size_t next_foot = 0;
  for (int i = 0; i < frame.characters_size(); ++i) {
    const pb::CharacterPose& c = frame.characters(i);
    DecodedCharacter& dc = d->characters[i];
    dc.error.clear();
    dc.settings_index = -1;
    dc.foot_count = static_cast<uint32_t>(c.feet_size());
    dc.input.character_id = c.character_id();
    dc.input.root_position = FromProto(c.root_position());
    dc.input.root_rotation =
        c.has_root_rotation() ? FromProto(c.root_rotation()) : glm::quat(1.0f, 0.0f, 0.0f, 0.0f);
    dc.input.root_velocity_mps = FromProto(c.root_velocity());
    dc.input.time_s = frame.time_s();
    for (int f = 0; f < c.feet_size(); ++f) {
      const pb::FootPose& in = c.feet(f);
      core::FootInput& foot = d->feet[next_foot + f];
      foot.ankle_position = FromProto(in.ankle_position());
      foot.ankle_rotation = FromProto(in.ankle_rotation());
      foot.toe_position.reset();
      if (in.has_toe_position()) foot.toe_position = FromProto(in.toe_position());
      foot.contact_weight.reset();
      if (in.has_contact_weight()) foot.contact_weight = in.contact_weight();
      foot.hip_position.reset();
      if (in.has_hip_position()) foot.hip_position = FromProto(in.hip_position());
      foot.leg_length_m.reset();
      if (in.has_leg_length_m()) foot.leg_length_m = in.leg_length_m();
    }
    dc.input.feet = std::span<const core::FootInput>(d->feet.data() + next_foot, c.feet_size());
    next_foot += c.feet_size();
  }
}

core::Status DecodePacked(const pb::PoseFrame& frame, DecodedFrame* d) {
  const pb::PackedPoses& p = frame.packed();
  const size_t n = p.character_ids_size();
  if (static_cast<size_t>(p.feet_counts_size()) != n) {
    return core::InvalidArgument(fmt::format("packed.feet_counts has {} entries for {} characters",
                                             p.feet_counts_size(), n));
  }
  if (static_cast<size_t>(p.roots_size()) != n * kRootFloats) {
    return core::InvalidArgument(fmt::format("packed.roots has {} floats (must be {} x {})",
                                             p.roots_size(), kRootFloats, n));
  }
  size_t total_feet = 0;
  for (uint32_t count : p.feet_counts()) total_feet += count;
  if (static_cast<size_t>(p.feet_size()) != total_feet * kFootFloats) {
    return core::InvalidArgument(fmt::format("packed.feet has {} floats (must be {} x {} feet)",
                                             p.feet_size(), kFootFloats, total_feet));
  }
  const bool hips = p.hip_positions_size() > 0;
  if (hips && static_cast<size_t>(p.hip_positions_size()) != total_feet * 3) {
    return core::InvalidArgument(
        fmt::format("packed.hip_positions has {} floats (must be empty or 3 x {} feet)",
                    p.hip_positions_size(), total_feet));
  }
  const bool legs = p.leg_lengths_m_size() > 0;
  if (legs && static_cast<size_t>(p.leg_lengths_m_size()) != total_feet) {
    return core::InvalidArgument(
        fmt::format("packed.leg_lengths_m has {} floats (must be empty or 1 x {} feet)",
                    p.leg_lengths_m_size(), total_feet));
  }
  d->feet.resize(total_feet);
  d->characters.resize(n);
  const float* roots = p.roots().data();
  const float* feet = p.feet().data();
  size_t next_foot = 0;
  for (size_t i = 0; i < n; ++i) {
    DecodedCharacter& dc = d->characters[i];
    const float* r = roots + i * kRootFloats;
    dc.error.clear();
    dc.settings_index = -1;
    dc.foot_count = p.feet_counts(static_cast<int>(i));
    dc.input.character_id = p.character_ids(static_cast<int>(i));
    dc.input.root_position = {r[0], r[1], r[2]};
    dc.input.root_rotation = core::QuatFromXyzw(r[3], r[4], r[5], r[6]);
    dc.input.root_velocity_mps = {r[7], r[8], r[9]};
    dc.input.time_s = frame.time_s();
    for (uint32_t f = 0; f < dc.foot_count; ++f) {
      const float* in = feet + (next_foot + f) * kFootFloats;
      core::FootInput& foot = d->feet[next_foot + f];
      foot.ankle_position = {in[0], in[1], in[2]};
      foot.ankle_rotation = core::QuatFromXyzw(in[3], in[4], in[5], in[6]);
      foot.toe_position.reset();
      if (!std::isnan(in[7])) foot.toe_position = glm::vec3(in[7], in[8], in[9]);
      foot.contact_weight.reset();
      if (!std::isnan(in[10])) foot.contact_weight = in[10];
      const size_t k = next_foot + f;
      foot.hip_position.reset();
      if (hips && !std::isnan(p.hip_positions(static_cast<int>(3 * k)))) {
        const float* h = p.hip_positions().data() + 3 * k;
        foot.hip_position = glm::vec3(h[0], h[1], h[2]);
      }
      foot.leg_length_m.reset();
      if (legs && !std::isnan(p.leg_lengths_m(static_cast<int>(k)))) {
        foot.leg_length_m = p.leg_lengths_m(static_cast<int>(k));
      }
    }
    dc.input.feet = std::span<const core::FootInput>(d->feet.data() + next_foot, dc.foot_count);
    next_foot += dc.foot_count;
  }
  return core::Status::Ok();
}

void EncodeFoot(const core::FootOutput& f, pb::FootCorrection* out) {
  ToProto(f.ik_position, out->mutable_ik_position());
  ToProto(f.ik_rotation, out->mutable_ik_rotation());
  out->set_position_weight(f.position_weight);
  out->set_rotation_weight(f.rotation_weight);
  out->set_grounded(f.grounded);
  ToProto(f.ground_point, out->mutable_ground_point());
  ToProto(f.ground_normal, out->mutable_ground_normal());
  out->set_ground_layer(f.ground_layer);
  out->set_locked(f.locked);
  out->set_contact_weight(f.contact_weight);
  out->set_plant_predicted(f.plant_predicted);
  if (f.plant_predicted) {
    ToProto(f.plant_point, out->mutable_plant_point());
    ToProto(f.plant_normal, out->mutable_plant_normal());
    out->set_plant_time_s(f.plant_time_s);
  } else {
    out->clear_plant_point();
    out->clear_plant_normal();
    out->set_plant_time_s(0.0f);
  }
  out->set_ground_part_id(f.ground_part_id);
  if (f.ground_part_id != 0) {
    ToProto(f.ground_velocity_mps, out->mutable_ground_velocity());
  } else {
    out->clear_ground_velocity();
  }
}

pb::SurfaceClass SurfaceToProto(core::SurfaceClass s) {
  switch (s) {
    case core::SurfaceClass::kNone:
      return pb::SURFACE_CLASS_UNSPECIFIED;
    case core::SurfaceClass::kFlat:
      return pb::SURFACE_CLASS_FLAT;
    case core::SurfaceClass::kSlope:
      return pb::SURFACE_CLASS_SLOPE;
    case core::SurfaceClass::kStairs:
      return pb::SURFACE_CLASS_STAIRS;
  }
  return pb::SURFACE_CLASS_UNSPECIFIED;
}

void EncodeGround(const core::GroundProbe& g, pb::GroundProbe* out) {
  out->set_grounded(g.grounded);
  out->set_ground_height_m(g.ground_height_m);
  ToProto(g.ground_normal, out->mutable_ground_normal());
  out->set_surface(SurfaceToProto(g.surface));
  out->set_slope_deg(g.slope_deg);
  out->set_step_ahead(g.step_ahead);
  out->set_step_height_m(g.step_height_m);
  out->set_step_climbable(g.step_climbable);
  out->set_ground_layer(g.ground_layer);
}

void EncodeNested(const DecodedFrame& d, pb::CorrectionFrame* out) {
  auto* characters = out->mutable_characters();
  // Keep the message objects (and their capacity) for the next frame of the stream.
  while (characters->size() > static_cast<int>(d.characters.size())) characters->RemoveLast();
  for (size_t i = 0; i < d.characters.size(); ++i) {
    pb::CharacterCorrection* c =
        static_cast<int>(i) < characters->size() ? characters->Mutable(i) : characters->Add();
    const DecodedCharacter& dc = d.characters[i];
    c->set_character_id(dc.input.character_id);
    if (!dc.error.empty()) {
      c->set_error(dc.error);
      c->clear_feet();
      c->clear_pelvis_offset();
      c->clear_ground();
      continue;
    }
    c->clear_error();
    const core::CharacterOutput& o = d.outputs[i];
    ToProto(o.pelvis_offset, c->mutable_pelvis_offset());
    EncodeGround(o.ground, c->mutable_ground());
    auto* feet = c->mutable_feet();
    while (feet->size() > static_cast<int>(o.feet.size())) feet->RemoveLast();
    for (size_t f = 0; f < o.feet.size(); ++f) {
      EncodeFoot(o.feet[f], static_cast<int>(f) < feet->size() ? feet->Mutable(f) : feet->Add());
    }
  }
}

template <typename T>
T* Grow(google::protobuf::RepeatedField<T>* field, size_t count) {
  field->Resize(static_cast<int>(count), T{});
  return field->mutable_data();
}

void EncodePacked(const DecodedFrame& d, pb::CorrectionFrame* out) {
  pb::PackedCorrections* p = out->mutable_packed();
  const size_t n = d.characters.size();
  size_t total_feet = 0;
  for (const DecodedCharacter& c : d.characters) total_feet += c.foot_count;
  uint64_t* ids = Grow(p->mutable_character_ids(), n);
  float* pelvis = Grow(p->mutable_pelvis_offsets(), n * 3);
  float* feet = Grow(p->mutable_feet(), total_feet * kFootAnswerFloats);
  uint32_t* flags = Grow(p->mutable_foot_flags(), total_feet);
  float* contact = Grow(p->mutable_contact_weight(), total_feet);
  float* plant = Grow(p->mutable_plant(), total_feet * 4);
  float* ground_height = Grow(p->mutable_ground_height_m(), n);
  float* slope = Grow(p->mutable_slope_deg(), n);
  float* step = Grow(p->mutable_step_height_m(), n);
  uint32_t* ground_flags = Grow(p->mutable_ground_flags(), n);
  // Moving ground: per-foot arrays only when some foot stands on a part (static levels pay none).
  bool on_parts = false;
  for (size_t i = 0; i < n && !on_parts; ++i) {
    if (!d.characters[i].error.empty()) continue;
    for (const core::FootOutput& f : d.outputs[i].feet) on_parts = on_parts || f.ground_part_id;
  }
  uint32_t* part_ids = nullptr;
  float* ground_velocities = nullptr;
  if (on_parts) {
    part_ids = Grow(p->mutable_ground_part_ids(), total_feet);
    ground_velocities = Grow(p->mutable_ground_velocities(), total_feet * 3);
    std::fill_n(part_ids, total_feet, 0u);
    std::fill_n(ground_velocities, total_feet * 3, 0.0f);
  } else {
    p->clear_ground_part_ids();
    p->clear_ground_velocities();
  }
  p->mutable_errors()->clear();
  size_t foot = 0;
  for (size_t i = 0; i < n; ++i) {
    const DecodedCharacter& dc = d.characters[i];
    ids[i] = dc.input.character_id;
    if (!dc.error.empty()) {
      // Arrays stay aligned with the request's feet_counts: zero weights, no flags.
      (*p->mutable_errors())[static_cast<uint32_t>(i)] = dc.error;
      std::fill_n(pelvis + i * 3, 3, 0.0f);
      std::fill_n(feet + foot * kFootAnswerFloats, dc.foot_count * kFootAnswerFloats, 0.0f);
      std::fill_n(flags + foot, dc.foot_count, 0u);
      std::fill_n(contact + foot, dc.foot_count, 0.0f);
      std::fill_n(plant + foot * 4, dc.foot_count * 4, 0.0f);
      ground_height[i] = slope[i] = step[i] = 0.0f;
      ground_flags[i] = 0;
      foot += dc.foot_count;
      continue;
    }
    const core::CharacterOutput& o = d.outputs[i];
    pelvis[i * 3 + 0] = o.pelvis_offset.x;
    pelvis[i * 3 + 1] = o.pelvis_offset.y;
    pelvis[i * 3 + 2] = o.pelvis_offset.z;
    const core::GroundProbe& g = o.ground;
    ground_height[i] = g.ground_height_m;
    slope[i] = g.slope_deg;
    step[i] = g.step_height_m;
    ground_flags[i] =
        (g.grounded ? 1u : 0u) | (g.step_ahead ? 2u : 0u) | (g.step_climbable ? 4u : 0u) |
        (static_cast<uint32_t>(SurfaceToProto(g.surface)) << 8) | ((g.ground_layer & 0xFFu) << 16);
    for (const core::FootOutput& f : o.feet) {
      float* a = feet + foot * kFootAnswerFloats;
      a[0] = f.ik_position.x;
      a[1] = f.ik_position.y;
      a[2] = f.ik_position.z;
      a[3] = f.ik_rotation.x;
      a[4] = f.ik_rotation.y;
      a[5] = f.ik_rotation.z;
      a[6] = f.ik_rotation.w;
      a[7] = f.position_weight;
      a[8] = f.rotation_weight;
      a[9] = f.ground_point.x;
      a[10] = f.ground_point.y;
      a[11] = f.ground_point.z;
      a[12] = f.ground_normal.x;
      a[13] = f.ground_normal.y;
      a[14] = f.ground_normal.z;
      flags[foot] = (f.grounded ? 1u : 0u) | (f.locked ? 2u : 0u) | (f.plant_predicted ? 4u : 0u) |
                    ((f.ground_layer & 0xFFu) << 8);
      contact[foot] = f.contact_weight;
      float* pl = plant + foot * 4;
      pl[0] = f.plant_point.x;
      pl[1] = f.plant_point.y;
      pl[2] = f.plant_point.z;
      pl[3] = f.plant_time_s;
      if (on_parts) {
        part_ids[foot] = f.ground_part_id;
        ground_velocities[foot * 3 + 0] = f.ground_velocity_mps.x;
        ground_velocities[foot * 3 + 1] = f.ground_velocity_mps.y;
        ground_velocities[foot * 3 + 2] = f.ground_velocity_mps.z;
      }
      ++foot;
    }
  }
}

}  // namespace

glm::vec3 FromProto(const pb::Vec3& v) { return {v.x(), v.y(), v.z()}; }
glm::quat FromProto(const pb::Quat& q) { return core::QuatFromXyzw(q.x(), q.y(), q.z(), q.w()); }
void ToProto(const glm::vec3& v, pb::Vec3* out) {
  out->set_x(v.x);
  out->set_y(v.y);
  out->set_z(v.z);
}
void ToProto(const glm::quat& q, pb::Quat* out) {
  out->set_x(q.x);
  out->set_y(q.y);
  out->set_z(q.z);
  out->set_w(q.w);
}

void ToProto(const level::LevelInfo& info, pb::LevelInfo* out) {
  out->set_level_id(info.level_id);
  out->set_version(info.version);
  out->set_triangle_count(info.triangle_count);
  out->set_vertex_count(info.vertex_count);
  ToProto(info.bounds_min, out->mutable_bounds_min());
  ToProto(info.bounds_max, out->mutable_bounds_max());
  out->set_memory_bytes(info.memory_bytes);
  out->set_build_ms(info.build_ms);
  out->mutable_layer_triangle_counts()->Assign(info.layer_triangle_counts.begin(),
                                               info.layer_triangle_counts.end());
  out->set_part_count(static_cast<uint32_t>(info.part_ids.size()));
  out->mutable_part_ids()->Assign(info.part_ids.begin(), info.part_ids.end());
}

core::StatusOr<std::vector<level::PartRule>> PartRulesFromProto(
    const google::protobuf::RepeatedPtrField<pb::PartRule>& rules) {
  std::vector<level::PartRule> out;
  out.reserve(rules.size());
  for (int i = 0; i < rules.size(); ++i) {
    if (rules[i].part_id() == 0) {
      return core::InvalidArgument(fmt::format("part_rules[{}].part_id is 0 (must be >= 1)", i));
    }
    if (rules[i].pattern().empty()) {
      return core::InvalidArgument(fmt::format("part_rules[{}].pattern is empty", i));
    }
    out.push_back({rules[i].pattern(), rules[i].part_id()});
  }
  return out;
}

core::Status FromProto(const google::protobuf::RepeatedPtrField<pb::PartTransform>& parts,
                       const char* prefix, std::vector<core::PartMotion>* out) {
  out->resize(static_cast<size_t>(parts.size()));
  for (int i = 0; i < parts.size(); ++i) {
    const pb::PartTransform& in = parts[i];
    const std::string name = fmt::format("{}[{}]", prefix, i);
    if (in.part_id() == 0) {
      return core::InvalidArgument(name + ".part_id is 0 (the static mesh is not a part)");
    }
    core::PartMotion& m = (*out)[static_cast<size_t>(i)];
    m.part_id = in.part_id();
    m.position = FromProto(in.position());
    m.rotation = in.has_rotation() ? FromProto(in.rotation()) : glm::quat(1.0f, 0, 0, 0);
    m.velocity_mps = FromProto(in.velocity());
    m.angular_velocity_rps = FromProto(in.angular_velocity());
    std::string e = CheckVec(m.position, std::numeric_limits<float>::max(), name + ".position");
    if (e.empty()) {
      e = CheckVec(m.velocity_mps, std::numeric_limits<float>::max(), name + ".velocity");
    }
    if (e.empty()) {
      e = CheckVec(m.angular_velocity_rps, std::numeric_limits<float>::max(),
                   name + ".angular_velocity");
    }
    if (e.empty()) e = CheckQuat(m.rotation, 1e-2f, name + ".rotation");
    if (!e.empty()) return core::InvalidArgument(e);
    m.rotation = glm::normalize(m.rotation);
  }
  return core::Status::Ok();
}

core::StatusOr<std::vector<level::LayerRule>> FromProto(
    const google::protobuf::RepeatedPtrField<pb::LayerRule>& rules) {
  std::vector<level::LayerRule> out;
  out.reserve(rules.size());
  for (int i = 0; i < rules.size(); ++i) {
    if (rules[i].layer() > 31) {
      return core::InvalidArgument(
          fmt::format("layer_rules[{}].layer is {} (must be within [0, 31])", i, rules[i].layer()));
    }
    if (rules[i].pattern().empty()) {
      return core::InvalidArgument(fmt::format("layer_rules[{}].pattern is empty", i));
    }
    out.push_back({rules[i].pattern(), rules[i].layer()});
  }
  return out;
}

core::Status ApplySettings(const pb::SolverSettings& p, const char* prefix,
                           core::SolverSettings* s) {
  if (p.has_algorithm()) {
    switch (p.algorithm()) {
      case pb::ALGORITHM_ANKLE:
        s->algorithm = core::Algorithm::kAnkle;
        break;
      case pb::ALGORITHM_TOES:
      case pb::ALGORITHM_UNSPECIFIED:
        s->algorithm = core::Algorithm::kToes;
        break;
      default:
        return core::InvalidArgument(fmt::format("{}algorithm is {} (not a known Algorithm)",
                                                 prefix, static_cast<int>(p.algorithm())));
    }
  }
#define FOOTFALL_APPLY(field) \
  if (p.has_##field()) s->field = p.field()
  FOOTFALL_APPLY(foot_height_m);
  FOOTFALL_APPLY(toe_height_m);
  FOOTFALL_APPLY(ray_start_above_m);
  FOOTFALL_APPLY(ray_length_below_m);
  FOOTFALL_APPLY(ik_layer_mask);
  FOOTFALL_APPLY(foot_lock);
  FOOTFALL_APPLY(body_layer_mask);
  FOOTFALL_APPLY(probe_count);
  FOOTFALL_APPLY(probe_heel_offset_m);
  FOOTFALL_APPLY(probe_ball_offset_m);
  FOOTFALL_APPLY(probe_side_offset_m);
  FOOTFALL_APPLY(max_foot_angle_deg);
  FOOTFALL_APPLY(smoothing_hz);
  FOOTFALL_APPLY(lock_release_distance_m);
  FOOTFALL_APPLY(lock_blend_time_s);
  FOOTFALL_APPLY(pelvis);
  FOOTFALL_APPLY(pelvis_max_offset_m);
  FOOTFALL_APPLY(pelvis_max_speed_mps);
  FOOTFALL_APPLY(step_min_height_m);
  FOOTFALL_APPLY(step_max_height_m);
  FOOTFALL_APPLY(plant_prediction);
  FOOTFALL_APPLY(contact_height_m);
  FOOTFALL_APPLY(contact_release_height_m);
  FOOTFALL_APPLY(contact_speed_mps);
  FOOTFALL_APPLY(contact_release_speed_mps);
  FOOTFALL_APPLY(capsule_radius_m);
  FOOTFALL_APPLY(step_look_ahead_s);
  FOOTFALL_APPLY(leg_length_m);
  FOOTFALL_APPLY(planted_max_speed_mps);
#undef FOOTFALL_APPLY
  return s->Validate(prefix);
}

core::Status AppendMeshChunk(const pb::MeshChunk& chunk, size_t chunk_index,
                             level::MeshData* mesh) {
  const std::string name = fmt::format("chunks[{}]", chunk_index);
  if (chunk.has_layer() && chunk.layer() > 31) {
    return core::InvalidArgument(
        fmt::format("{}.layer is {} (must be within [0, 31])", name, chunk.layer()));
  }
  if (chunk.positions_size() % 3 != 0) {
    return core::InvalidArgument(fmt::format("{}.positions has {} floats (not a multiple of 3)",
                                             name, chunk.positions_size()));
  }
  if (chunk.indices_size() % 3 != 0) {
    return core::InvalidArgument(
        fmt::format("{}.indices has {} entries (not a multiple of 3)", name, chunk.indices_size()));
  }
  for (int i = 0; i < chunk.positions_size(); ++i) {
    if (!std::isfinite(chunk.positions(i))) {
      return core::InvalidArgument(
          fmt::format("{}.positions[{}] is {}", name, i, Describe(chunk.positions(i))));
    }
  }
  const uint32_t vertices = static_cast<uint32_t>(chunk.positions_size() / 3);
  for (int i = 0; i < chunk.indices_size(); ++i) {
    if (chunk.indices(i) >= vertices) {
      return core::InvalidArgument(
          fmt::format("{}.indices[{}] is {} (beyond {} vertices in this chunk)", name, i,
                      chunk.indices(i), vertices));
    }
  }
  const uint32_t base = static_cast<uint32_t>(mesh->vertex_count());
  level::MeshGroup group;
  if (!chunk.name().empty()) group.names.push_back(chunk.name());
  group.first_triangle = static_cast<uint32_t>(mesh->triangle_count());
  group.triangle_count = static_cast<uint32_t>(chunk.indices_size() / 3);
  group.explicit_layer = chunk.has_layer() ? static_cast<int32_t>(chunk.layer()) : -1;
  group.part_id = chunk.part_id();
  mesh->positions.insert(mesh->positions.end(), chunk.positions().begin(), chunk.positions().end());
  // No exact reserve here: growing by each chunk's size would reallocate on every chunk
  // (quadratic copying); push_back grows geometrically.
  for (uint32_t index : chunk.indices()) mesh->indices.push_back(base + index);
  mesh->groups.push_back(std::move(group));
  return core::Status::Ok();
}

core::Status FromProto(const pb::RaycastRequest& request, const Limits& limits,
                       std::vector<core::GroundRay>* rays) {
  if (static_cast<uint64_t>(request.rays_size()) > limits.max_rays_per_request) {
    return core::ResourceExhausted(fmt::format("rays has {} rays (limit {})", request.rays_size(),
                                               limits.max_rays_per_request));
  }
  rays->resize(request.rays_size());
  for (int i = 0; i < request.rays_size(); ++i) {
    const pb::Ray& in = request.rays(i);
    const std::string name = fmt::format("rays[{}]", i);
    core::GroundRay& ray = (*rays)[i];
    ray.origin = FromProto(in.origin());
    const glm::vec3 direction = FromProto(in.direction());
    std::string e = CheckVec(ray.origin, limits.max_coordinate_m, name + ".origin");
    if (e.empty()) e = CheckVec(direction, std::numeric_limits<float>::max(), name + ".direction");
    if (e.empty() && !(in.max_distance_m() >= 0.0f && std::isfinite(in.max_distance_m()))) {
      e = fmt::format("{}.max_distance_m is {} (must be finite and >= 0)", name,
                      Describe(in.max_distance_m()));
    }
    if (!e.empty()) return core::InvalidArgument(e);
    const float length = glm::length(direction);
    ray.direction = length > 0.0f ? direction / length : glm::vec3(0.0f);
    ray.max_distance_m = in.max_distance_m() > 0.0f ? in.max_distance_m() : kDefaultRayLengthM;
    ray.layer_mask = in.has_layer_mask() ? in.layer_mask() : core::kAllLayers;
  }
  return core::Status::Ok();
}

void ToProto(const core::GroundHit& hit, pb::RayHit* out) {
  out->set_hit(hit.hit);
  if (!hit.hit) return;
  out->set_distance_m(hit.distance_m);
  ToProto(hit.point, out->mutable_point());
  ToProto(hit.normal, out->mutable_normal());
  out->set_layer(hit.layer);
  out->set_triangle_index(hit.triangle_index);
  out->set_part_id(hit.part_id);
}

core::Status DecodeFrame(const pb::PoseFrame& frame, const core::SolverSettings& base_settings,
                         const Limits& limits, DecodedFrame* d) {
  if (frame.characters_size() > 0 && frame.has_packed()) {
    return core::InvalidArgument("frame has both characters and packed (send one form)");
  }
  if (!std::isfinite(frame.time_s())) {
    return core::InvalidArgument(fmt::format("time_s is {}", frame.time_s()));
  }
  d->settings = base_settings;
  if (frame.has_settings()) {
    core::Status s = ApplySettings(frame.settings(), "settings.", &d->settings);
    if (!s.ok()) return s;
  }
  if (core::Status s = FromProto(frame.parts(), "parts", &d->parts); !s.ok()) return s;
  d->parts_velocity_given.resize(d->parts.size());
  for (size_t i = 0; i < d->parts.size(); ++i) {
    const pb::PartTransform& in = frame.parts(static_cast<int>(i));
    d->parts_velocity_given[i] =
        static_cast<uint8_t>((in.has_velocity() ? 1 : 0) | (in.has_angular_velocity() ? 2 : 0));
  }
  d->packed = frame.has_packed();
  const size_t count = d->packed ? frame.packed().character_ids_size() : frame.characters_size();
  if (count > limits.max_characters_per_frame) {
    return core::ResourceExhausted(
        fmt::format("frame has {} characters (limit {})", count, limits.max_characters_per_frame));
  }
  if (d->packed) {
    core::Status s = DecodePacked(frame, d);
    if (!s.ok()) return s;
  } else {
    DecodeNested(frame, d);
  }
  d->overrides.clear();
  for (size_t i = 0; i < d->characters.size(); ++i) {
    DecodedCharacter& c = d->characters[i];
    c.error = CheckCharacter(c, i, limits);
    if (!c.error.empty()) continue;
    if (!d->packed && frame.characters(static_cast<int>(i)).has_settings()) {
      core::SolverSettings override_settings = d->settings;
      const std::string prefix = fmt::format("characters[{}].settings.", i);
      core::Status s = ApplySettings(frame.characters(static_cast<int>(i)).settings(),
                                     prefix.c_str(), &override_settings);
      if (!s.ok()) {
        c.error = s.message();
        continue;
      }
      c.settings_index = static_cast<int>(d->overrides.size());
      d->overrides.push_back(override_settings);
    }
  }
  // Rotations within tolerance are renormalized so the solver sees unit quaternions.
  for (core::FootInput& foot : d->feet) foot.ankle_rotation = Normalized(foot.ankle_rotation);
  for (DecodedCharacter& c : d->characters)
    c.input.root_rotation = Normalized(c.input.root_rotation);
  d->outputs.resize(d->characters.size());
  return core::Status::Ok();
}

void EncodeCorrections(const DecodedFrame& decoded, pb::CorrectionFrame* out) {
  if (decoded.packed) {
    out->clear_characters();
    EncodePacked(decoded, out);
  } else {
    out->clear_packed();
    EncodeNested(decoded, out);
  }
}

}  // namespace footfall::service

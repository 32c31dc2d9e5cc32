#include "tests/bench/pose_frames.h"

namespace footfall::bench {
namespace {

namespace pb = ::footfall::v1;

void Set(const glm::vec3& v, pb::Vec3* out) {
  out->set_x(v.x);
  out->set_y(v.y);
  out->set_z(v.z);
}

void Set(const glm::quat& q, pb::Quat* out) {
  out->set_x(q.x);
  out->set_y(q.y);
  out->set_z(q.z);
  out->set_w(q.w);
}

}  // namespace

std::string_view WireFormName(WireForm form) {
  return form == WireForm::kNested ? "nested" : "packed";
}

void FillFrame(std::span<const BenchCharacter> characters, WireForm form, pb::PoseFrame* frame) {
  frame->clear_characters();
  frame->clear_packed();
  if (form == WireForm::kNested) {
    for (const BenchCharacter& c : characters) {
      pb::CharacterPose* pose = frame->add_characters();
      pose->set_character_id(c.character_id);
      Set(c.root_position, pose->mutable_root_position());
      Set(c.root_rotation, pose->mutable_root_rotation());
      Set(c.root_velocity_mps, pose->mutable_root_velocity());
      for (const BenchFoot& f : c.feet) {
        pb::FootPose* foot = pose->add_feet();
        Set(f.ankle_position, foot->mutable_ankle_position());
        Set(f.ankle_rotation, foot->mutable_ankle_rotation());
        Set(f.toe_position, foot->mutable_toe_position());
        foot->set_contact_weight(f.contact_weight);
      }
    }
    return;
  }
  pb::PackedPoses* packed = frame->mutable_packed();
  packed->mutable_character_ids()->Reserve(static_cast<int>(characters.size()));
  packed->mutable_roots()->Reserve(static_cast<int>(characters.size() * 10));
  packed->mutable_feet()->Reserve(static_cast<int>(characters.size() * 2 * 11));
  for (const BenchCharacter& c : characters) {
    packed->add_character_ids(c.character_id);
    packed->add_feet_counts(static_cast<uint32_t>(c.feet.size()));
    for (float v : {c.root_position.x, c.root_position.y, c.root_position.z, c.root_rotation.x,
                    c.root_rotation.y, c.root_rotation.z, c.root_rotation.w, c.root_velocity_mps.x,
                    c.root_velocity_mps.y, c.root_velocity_mps.z}) {
      packed->add_roots(v);
    }
    for (const BenchFoot& f : c.feet) {
      for (float v :
           {f.ankle_position.x, f.ankle_position.y, f.ankle_position.z, f.ankle_rotation.x,
            f.ankle_rotation.y, f.ankle_rotation.z, f.ankle_rotation.w, f.toe_position.x,
            f.toe_position.y, f.toe_position.z, f.contact_weight}) {
        packed->add_feet(v);
      }
    }
  }
}

size_t AnsweredFeet(const pb::CorrectionFrame& answer) {
  if (answer.has_packed()) return static_cast<size_t>(answer.packed().foot_flags_size());
  size_t feet = 0;
  for (const pb::CharacterCorrection& c : answer.characters()) feet += c.feet_size();
  return feet;
}

size_t AnswerErrors(const pb::CorrectionFrame& answer) {
  if (!answer.error().empty()) return 1;
  if (answer.has_packed()) return answer.packed().errors_size();
  size_t errors = 0;
  for (const pb::CharacterCorrection& c : answer.characters()) errors += !c.error().empty();
  return errors;
}

}  // namespace footfall::bench

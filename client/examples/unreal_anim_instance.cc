#include "client/examples/unreal_anim_instance.h"

#include <chrono>

namespace footfall::unreal_example {
namespace {

footfall::Vec3 ToFootfall(const FVector& v) {
  return {static_cast<float>(v.X), static_cast<float>(v.Y), static_cast<float>(v.Z)};
}
footfall::Quat ToFootfall(const FQuat& q) {
  return {static_cast<float>(q.X), static_cast<float>(q.Y), static_cast<float>(q.Z),
          static_cast<float>(q.W)};
}
FVector ToUnreal(const footfall::Vec3& v) { return {v.x, v.y, v.z}; }
FQuat ToUnreal(const footfall::Quat& q) { return {q.x, q.y, q.z, q.w}; }

}  // namespace

bool UFootfallAnimInstance::NativeInitializeAnimation() {
  footfall::ClientOptions options;
  options.require_connection = false;  // never wait for the server in the game thread
  options.connect_timeout = std::chrono::milliseconds(0);
  auto client = footfall::Client::Connect(ServerAddress, options);
  if (!client.ok()) {
    LastError = client.status().message();
    return false;
  }
  client_ = std::move(*client);
  footfall::SessionOptions session_options;
  session_options.level_id = LevelId;
  session_options.frame = footfall::EngineFrame::kUnreal;  // cm, Z up, left-handed, in and out
  footfall::SolverSettings settings;
  settings.foot_height_m = FootHeightCm * 0.01f;  // settings are meters in every frame
  session_options.settings = settings;
  auto session = client_->OpenSession(session_options);
  if (!session.ok()) {
    LastError = session.status().message();
    return false;
  }
  session_ = std::move(*session);
  pose_.characters.resize(1);
  pose_.characters[0].feet.resize(2);
  return true;
}

void UFootfallAnimInstance::NativeUpdateAnimation(float DeltaSeconds,
                                                  const FAnimatedFeet& Animated) {
  if (!session_) return;
  time_s_ += DeltaSeconds;
  // 1. The animated pose of this frame, in Unreal's units and axes (no conversion here: the
  //    session converts to the canonical frame once, in the client library).
  pose_.time_s = time_s_;
  footfall::CharacterPose& character = pose_.characters[0];
  character.character_id = CharacterId;
  character.root_position = ToFootfall(Animated.ActorLocation);
  character.root_rotation = ToFootfall(Animated.ActorRotation);
  character.root_velocity = ToFootfall(Animated.Velocity);
  const FVector* ankles[2] = {&Animated.FootL, &Animated.FootR};
  const FVector* balls[2] = {&Animated.BallL, &Animated.BallR};
  const FQuat* rotations[2] = {&Animated.FootRotationL, &Animated.FootRotationR};
  const float contacts[2] = {Animated.ContactL, Animated.ContactR};
  for (int k = 0; k < 2; ++k) {
    footfall::FootPose& foot = character.feet[k];
    foot.ankle_position = ToFootfall(*ankles[k]);
    foot.ankle_rotation = ToFootfall(*rotations[k]);
    foot.toe_position = ToFootfall(*balls[k]);
    foot.contact_weight.reset();
    if (contacts[k] >= 0.0f) foot.contact_weight = contacts[k];
  }
  // 2. Hand it to the stream: never blocks (latest wins).
  session_->Submit(pose_);
  // 3. The newest answer (to an earlier frame): never blocks; its weights are already faded
  //    while the server is away, so alpha 0 plays the animation as it is.
  const footfall::LatestStatus status = session_->Latest(&answer_);
  Connected = status.connected;
  LeftFootAlpha = RightFootAlpha = 0.0f;
  PelvisOffset = {};
  if (!status.available) return;
  for (const footfall::CharacterCorrection& c : answer_.characters) {
    if (c.character_id != CharacterId) continue;
    if (!c.error.empty() || c.feet.size() != 2) {
      LastError = c.error;
      return;
    }
    LeftFootEffector = ToUnreal(c.feet[0].ik_position);
    LeftFootRotation = ToUnreal(c.feet[0].ik_rotation);
    LeftFootAlpha = c.feet[0].position_weight;
    RightFootEffector = ToUnreal(c.feet[1].ik_position);
    RightFootRotation = ToUnreal(c.feet[1].ik_rotation);
    RightFootAlpha = c.feet[1].position_weight;
    PelvisOffset = ToUnreal(c.pelvis_offset);
  }
}

}  // namespace footfall::unreal_example

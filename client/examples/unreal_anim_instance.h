// Where footfall goes in an Unreal AnimInstance: a compiled stand-in for a UAnimInstance
// subclass, with Unreal's units (centimeters) and axes (left-handed, Z up, X forward, Y right).
// There is no Unreal Engine here to build a plugin against, so FVector / FQuat / the skeleton
// queries are minimal stand-ins with Unreal's names; the footfall calls are exactly the ones a
// plugin makes (tests/client/unreal_example_test.cc runs them against a real server).
//
// In a plugin: UFootfallAnimInstance : public UAnimInstance, the members below UPROPERTY
// (BlueprintReadOnly) read by two Two Bone IK nodes (Effector Location, world space, Alpha) and a
// Transform (Modify) Bone on the pelvis (Translation, Add to Existing, world space);
// NativeInitializeAnimation opens the session, NativeUpdateAnimation (or
// NativeThreadSafeUpdateAnimation: Submit and Latest never block and may run on a worker
// thread) sends the animated feet and reads the newest answer. The answer used in frame N is
// the one to frame N-1's pose: one frame late, never a stall.
#pragma once

#include <memory>
#include <string>

#include "footfall/client.h"
#include "footfall/session.h"
#include "footfall/types.h"

namespace footfall::unreal_example {

// Unreal's FVector (UE5: double components), centimeters, world: X forward, Y right, Z up.
struct FVector {
  double X = 0.0, Y = 0.0, Z = 0.0;
};
// Unreal's FQuat (X, Y, Z, W), world.
struct FQuat {
  double X = 0.0, Y = 0.0, Z = 0.0, W = 1.0;
};

// What a plugin reads from the skeletal mesh each update (GetSocketLocation / Rotation of
// foot_l, ball_l, foot_r, ball_r; the actor's location, rotation and velocity). Centimeters.
struct FAnimatedFeet {
  FVector ActorLocation;  // capsule bottom center
  FQuat ActorRotation;
  FVector Velocity;  // cm/s
  FVector FootL, BallL, FootR, BallR;
  FQuat FootRotationL, FootRotationR;
  float ContactL = -1.0f, ContactR = -1.0f;  // contact curves 0..1 (GetCurveValue); < 0: none
};

class UFootfallAnimInstance {
 public:
  // Editable in a plugin (UPROPERTY(EditAnywhere)).
  std::string ServerAddress = "127.0.0.1:50051";
  std::string LevelId = "unreal";
  uint64_t CharacterId = 1;
  float FootHeightCm = 8.0f;  // ankle above the sole (the solver takes meters: converted once)

  // Read by the AnimGraph (UPROPERTY(BlueprintReadOnly)); Unreal units and axes.
  FVector LeftFootEffector, RightFootEffector;        // world, cm
  FQuat LeftFootRotation, RightFootRotation;          // world
  float LeftFootAlpha = 0.0f, RightFootAlpha = 0.0f;  // 0: the animation as it is
  FVector PelvisOffset;                               // world, cm: add to the pelvis
  bool Connected = false;
  std::string LastError;  // a character's own error, or the session's

  // UAnimInstance::NativeInitializeAnimation: connect without waiting, open a session in
  // Unreal's frame. False (and LastError) only for bad arguments; a missing server is fine.
  bool NativeInitializeAnimation();
  // UAnimInstance::NativeUpdateAnimation, with what the skeleton gives this frame.
  void NativeUpdateAnimation(float DeltaSeconds, const FAnimatedFeet& Animated);

  footfall::Session* session() const { return session_.get(); }

 private:
  std::unique_ptr<footfall::Client> client_;
  std::unique_ptr<footfall::Session> session_;
  footfall::PoseFrame pose_;          // reused every frame (no allocation once warm)
  footfall::CorrectionFrame answer_;  // reused too
  double time_s_ = 0.0;
};

}  // namespace footfall::unreal_example

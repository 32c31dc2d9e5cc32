// The stages of core::SolveCharacter (solver.h), one function each, over a per-character working
// set. Internal to the core ring: solver.cc calls them in this order, the tests in tests/core call
// them one at a time on analytic ground. Every position is world space, meters; every rotation a
// unit quaternion in world space; every time seconds.
//
//   BeginFrame      time and history: dt, continuity (a jump resets the character), the spring
//   PlanCharacter   where each ray of the character goes in the one batch it casts
//   AimFootRays     probe: a foot's footprint rays and their ceilings
//   AimBodyRays     probe: the capsule's rays (body layers, foot layers) and the step probe ahead
//   SolveGroundProbe, AnimationFloor   the capsule's ground facts; the floor the animation walks on
//   FitFootprint    the plane under the foot: grounded, the live (unlocked) target, the heel lift
//   ReadGroundMotion, RideGround   moving ground: the part under the foot and its velocity there;
//                   the foot's state carried by its part's motion since last frame
//   ReadFootHistory the foot's speeds since the last frame
//   FootContact     the given curve, or contact derived from the animation (held on a stream)
//   PlantWhereSeen  derived touchdown: the answer restarts where the engine showed the foot
//   LockFoot        the lock state machine (foot_lock.h): the goal after locking
//   FootGoal        the ankle goal from the reference goal, the goal rotation, the base weight
//   PelvisTarget, SmoothPelvis         how far the hips come down, smoothed and rate-limited
//   SmoothFoot      the answer chasing its goal (critically damped, rate-limited while planted)
//   LimitReach      no answer beyond the leg (with the pelvis), or the reach taper (without)
//   WeighFoot       position and rotation weight, smoothed
//   StoreFootState  what the next frame needs of this one
//   StoreRide       the part the foot rides into the next frame, and where it stands now
//   AimPlantRay, ReadPlantHit          plant prediction for a swinging foot (a second batch)
//   OutputIsFinite, FallBackToAnimation   never a NaN or Inf answer
#pragma once

#include <cstddef>
#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>
#include <span>

#include "server/core/character_state.h"
#include "server/core/contact.h"
#include "server/core/footprint.h"
#include "server/core/ground_query.h"
#include "server/core/settings.h"
#include "server/core/smoothing.h"
#include "server/core/solver.h"

namespace footfall::core::stage {

// Time and history of one frame.
struct FrameClock {
  bool stateful = false;    // a CharacterState is given (a stream)
  bool continuous = false;  // the frame follows the last one (continuity.h)
  float dt_s = 0.0f;        // since the last frame when continuous, else 0
  bool smoothing = false;   // stateful, continuous and settings.smoothing_hz > 0
  SpringStep spring{};      // the critically damped step of smoothing_hz over dt_s
};

// A changed foot count is a new character as far as state goes; so is a frame that does not
// follow the last one (both reset `state`). `state` may be null (stateless).
FrameClock BeginFrame(const SolverSettings& settings, const CharacterInput& input,
                      CharacterState* state);

// The per-character constants of one frame, and its ray layout: [feet x probes][body][body on ik
// layers][ahead], then the plant rays (one per foot at most), then the gather area for the
// ceiling rule's re-casts.
struct CharacterPlan {
  FootprintLayout layout;
  size_t probes = 1;           // rays per foot
  size_t body_rays = 1;        // capsule rays: 1, or 5 (center and four around)
  bool ik_view = false;        // the capsule also looks at the foot layers
  bool look_ahead = false;     // the root moves: a step probe ahead
  size_t body_base = 0;        // index of the first capsule ray
  size_t ik_view_base = 0;     // of the first capsule ray on the foot layers
  size_t ahead_index = 0;      // of the step probe (when look_ahead)
  size_t ray_count = 0;        // of the main batch
  size_t plant_base = 0;       // first plant ray
  size_t gather_base = 0;      // first gather slot
  size_t capacity = 0;         // rays and hits in all
  glm::vec3 velocity_h{0.0f};  // the root's horizontal velocity, m/s
  float speed_h_mps = 0.0f;
  glm::vec3 root_forward{0.0f, 0.0f, 1.0f};  // the root's flattened forward
  glm::vec3 root_lateral{1.0f, 0.0f, 0.0f};  // up x forward
  float foot_ray_length_m = 0.0f;            // ray_start_above_m + ray_length_below_m
  float cos_max_tilt = 1.0f;                 // of settings.max_foot_angle_deg
  float sin_max_tilt = 0.0f;
};

CharacterPlan PlanCharacter(const SolverSettings& settings, const CharacterInput& input);

// Everything the solver works out for one foot between the stages of a frame.
struct FootWork {
  bool toes = false;                   // toes algorithm in use for this foot
  glm::vec3 reference{0.0f};           // the joint the rays are cast under
  float joint_height_m = 0.0f;         // that joint's height above the sole
  float animated_sole_y = 0.0f;        // world Y of the animated sole under the reference
  glm::vec3 flat_forward{0, 0, 1.0f};  // the seed's zFlat
  glm::vec3 flat_lateral{1.0f, 0, 0};  // the foot's local +X, flattened
  // FitFootprint: the plane fitted under the foot this frame (grounded feet only), the live
  // (unlocked) solution for the reference joint, the animation's heel lift (toes only).
  bool grounded = false;
  bool has_ground_plane = false;
  glm::vec3 ground_point{0.0f};
  glm::vec3 ground_normal{0.0f, 1.0f, 0.0f};
  float sole_height_m = 0.0f;  // animated sole above the support plane (+inf: no ground)
  glm::vec3 live_reference{0.0f};
  glm::quat live_ground_rotation{1.0f, 0, 0, 0};
  glm::quat heel_lift{1.0f, 0, 0, 0};
  // FitFootprint: the movable part under the foot (null: static ground or none). RideGround: the
  // velocity of the part the foot rode at the animated reference joint, world, m/s (else zero).
  const PartMotion* ground_part = nullptr;
  glm::vec3 ride_velocity_mps{0.0f};
  // ReadFootHistory.
  bool history = false;             // a previous frame of this foot exists (dt > 0)
  float reference_speed_mps = -1;   // reference joint less the root's vertical speed; <0 unknown
  float vertical_speed_mps = 0.0f;  // animated ankle, with history
  // FootContact.
  ContactPoints sole_points{};  // animated heel, ball, front (world)
  bool contact_given = false;
  float contact = 0.0f;
  // LockFoot, FootGoal: the goal after locking (unsmoothed): the reference joint's target and
  // the ground rotation, the foot rotation with the heel lift composed on top, the ankle target.
  glm::vec3 goal_reference{0.0f};
  glm::quat goal_ground_rotation{1.0f, 0, 0, 0};
  glm::quat goal_rotation{1.0f, 0, 0, 0};
  glm::vec3 goal_position{0.0f};
  float pin_fraction = 0.0f;  // 1 pinned .. 0 live
  bool locked = false;
  bool lock_taken = false;     // this frame
  float ground_factor = 0.0f;  // grounded, or held by a pin
  float base_weight = 0.0f;    // contact * ground_factor (before the reach taper)
  // AimPlantRay.
  int plant_ray = -1;  // index in the plant batch
  float plant_time_s = 0.0f;
};

// Probe: a foot's footprint rays (plan.probes of them) and their ceilings (max_y, world Y); also
// fills the animation's part of `w` (toes, reference, sole height, flat frame).
void AimFootRays(const SolverSettings& settings, const CharacterPlan& plan, const FootInput& foot,
                 FootWork* w, std::span<GroundRay> rays, std::span<float> max_y);

// Probe: the capsule's rays at plan.body_base (and plan.ik_view_base), the step probe at
// plan.ahead_index; `rays` and `max_y` are the whole main batch.
void AimBodyRays(const SolverSettings& settings, const CharacterPlan& plan,
                 const CharacterInput& input, std::span<GroundRay> rays, std::span<float> max_y);

// The capsule's ground facts from its hits (body layers, foot layers when they differ, the step
// probe ahead or null).
void SolveGroundProbe(const SolverSettings& settings, const CharacterInput& input,
                      std::span<const GroundHit> body, std::span<const GroundHit> ik_view,
                      const GroundHit* ahead, GroundProbe* probe);

// The animation's floor, world Y: the root, unless it is more than kAirborneHeight_m above the
// highest ground under its capsule (a jump), then that ground.
float AnimationFloor(const CharacterInput& input, const GroundProbe& probe,
                     std::span<const GroundHit> body);

// Fit the footprint: the support plane under the foot from its hits; grounded; the live target of
// the reference joint on it (the animated joint when not grounded); the toes' heel lift. Writes
// the ground facts of `o` (grounded, ground point, normal, layer).
void FitFootprint(const SolverSettings& settings, const CharacterPlan& plan, const FootInput& foot,
                  std::span<const GroundHit> foot_hits, FootWork* w, FootOutput* o);

// Moving ground: the motion of the part under a grounded foot (o->ground_part_id, from its
// support hit) into w->ground_part, and the ground's velocity at o->ground_point (v + w x r).
// A part the ground does not know is static ground.
void ReadGroundMotion(const GroundQuery& ground, FootWork* w, FootOutput* o);

// Moving ground: when the foot rode a part last frame (fs->ride_part_id) and `ground` still has
// it, every world-space point and rotation the state keeps (pin, release, smoothing, goal,
// animation history) is moved by the part's motion since last frame (rigid: rotation about the
// part's origin, then its travel), so the foot stays where it was on the part and its speeds are
// measured relative to it. Sets w->ride_velocity_mps. A part gone: the foot rides nothing.
void RideGround(const GroundQuery& ground, FootState* fs, FootWork* w);

// The foot's speeds over the last frame (`fs` null or uninitialized: no history).
void ReadFootHistory(const FrameClock& clock, const CharacterInput& input, const FootInput& foot,
                     const FootState* fs, FootWork* w);

// Contact: the given curve (clamped to [0, 1]); else, for a grounded foot, DerivedFootContact of
// the animated sole points against `floor_y` (the animation's floor, never the level's ground),
// held through short dips on a stream (HoldDerivedContact); else 0.
void FootContact(const SolverSettings& settings, const FrameClock& clock,
                 const CharacterInput& input, const FootInput& foot, float floor_y, FootState* fs,
                 FootWork* w);

// Hysteresis of derived contact on a stream (contact.h kMaxContactGap_s): a planted foot (contact
// >= 0.5) has contact 1, so it locks and is weighted at once; one whose contact dips below 0.5
// for less than kMaxContactGap_s stays planted.
void HoldDerivedContact(float dt_s, FootState* fs, float* contact);

// Derived contact on a stream, a foot that plants while its weight is below 1 (it was swinging:
// the engine showed it between the animation and the answer): the answer restarts from where the
// foot was seen last frame, mix(animated + pelvis offset, answer, weight), at weight 1 from now
// on, and its smoothing chases the goal from there (a lock taken this frame pins it there). A
// weight ramp instead would slide the planted foot from the animation to its goal while it
// stands. `last_pelvis_offset` is the offset answered last frame (world, meters).
void PlantWhereSeen(const FrameClock& clock, const FootWork& w, const glm::vec3& last_pelvis_offset,
                    FootState* fs);

// Lock (stateful only; `fs` null: the goal is the live target): StepFootLock on the reference
// joint's live target.
void LockFoot(const SolverSettings& settings, const FrameClock& clock, FootState* fs, FootWork* w);

// The foot's goal: rotation (ground rotation then heel lift), ankle target, ground factor and
// base weight, from the goal of LockFoot.
void FootGoal(const SolverSettings& settings, const FootInput& foot, FootWork* w);

// The ankle target for a reference-joint target, the ground rotation and the final rotation
// (with the heel lift): a rigid sole whose heel the animation lifts rolls over the front of its
// footprint; the toes algorithm carries the ankle by the animated ankle-to-toe vector.
glm::vec3 AnkleTarget(const FootWork& w, const FootInput& foot, const SolverSettings& settings,
                      const glm::vec3& reference, const glm::quat& ground_rotation,
                      const glm::quat& rotation);

// The reach of a foot's leg from its hip to its ankle, meters (FootInput.leg_length_m).
float LegReach(const FootInput& foot, const SolverSettings& settings);

// Pelvis target (<= 0, meters along Y): lowered by what the lowest planted foot needs: its drop
// below the animated ankle, and for a foot whose hip is given at least what brings its goal
// within the leg's reach; at most pelvis_max_offset_m; 0 with settings.pelvis off.
float PelvisTarget(const SolverSettings& settings, std::span<const FootWork> work,
                   std::span<const FootInput> feet);

// The pelvis offset's Y this frame (<= 0, meters): the target, smoothed and rate-limited on a
// continuous stream; updates the pelvis state of `state` (may be null).
float SmoothPelvis(const SolverSettings& settings, const FrameClock& clock, float target_m,
                   CharacterState* state);

// A foot's answer before its weight: the smoothed reference target and ground rotation (what the
// state keeps), their rates, and the ankle position and rotation answered.
struct FootAnswer {
  bool smoothed = false;  // SmoothFoot followed the goal (a continuous stream with history)
  glm::vec3 reference{0.0f};
  glm::quat ground_rotation{1.0f, 0, 0, 0};
  glm::vec3 position_rate_mps{0.0f};
  glm::vec3 rotation_rate_rps{0.0f};
  glm::vec3 position{0.0f};
  glm::quat rotation{1.0f, 0, 0, 0};
};

// Smoothing: the reference target and ground rotation follow the goal (the animation's own travel
// and turning carried, the rest chased critically damped, rate-limited while planted, never under
// the goal); a lock taken this frame moves its pin to the smoothed output. Unsmoothed (stateless,
// no history, smoothing off): the goal itself.
FootAnswer SmoothFoot(const SolverSettings& settings, const FrameClock& clock,
                      const FootInput& foot, FootState* fs, FootWork* w);

// Reach: with the pelvis on and the foot's hip given, an answer beyond the leg's reach rolls onto
// an end of its sole (the heel when the animation points the toes up, else the front; the pivot
// stays put), then what remains lifts it straight up (toward the hip only when the leg is too
// short even straight under it): never into the ground, no sliding. Otherwise the reach taper
// (contact.h ReachWeight) against `hip`. Returns the ground factor for the weight.
float LimitReach(const SolverSettings& settings, const FootInput& foot, const FootWork& w,
                 const glm::vec3& pelvis_offset, const glm::vec3& hip, FootAnswer* answer);

// A foot's weight: answered, and what the state keeps of its smoothing.
struct FootWeight {
  float weight = 0.0f;    // position and rotation weight answered
  float smoothed = 0.0f;  // the smoothed weight (state)
  float rate_per_s = 0.0f;
  float target = 0.0f;  // this frame's goal of the smoothed weight
};

// Weight: contact * ground factor, smoothed on a stream; with derived contact a foot that the
// animation (moved down by `pelvis_y_m`) puts into the ground is weighted 1 at once.
FootWeight WeighFoot(const FrameClock& clock, const FootWork& w, const FootState* fs, bool smoothed,
                     float ground_factor, float pelvis_y_m);

// What the next frame needs of this one.
void StoreFootState(const FrameClock& clock, const FootInput& foot, const FootWork& w,
                    const FootAnswer& answer, const FootWeight& weight, FootState* fs);

// The part the foot rides next frame (the one it was locked on while locked, else the one under
// it) and where that part stands now.
void StoreRide(const FootWork& w, FootState* fs);

// Plant prediction for a swinging, unlocked foot: the ray under where it will land and the time
// until then (w->plant_time_s). False when there is nothing to predict or to measure the fall
// against.
bool AimPlantRay(const SolverSettings& settings, const CharacterPlan& plan, const FootOutput& o,
                 const GroundProbe& probe, FootWork* w, GroundRay* ray, float* max_y);
// The landing ground from that ray's hit. On a movable part (GroundHit.part_id, `ground`'s
// FindPart) the part moves on until the landing: the plant point is the ground under the same
// landing spot plant_time_s later (the hit's tangent plane carried by the part's velocity and
// angular velocity), its normal turned with the part.
void ReadPlantHit(const GroundQuery& ground, const FootWork& w, const GroundHit& hit,
                  FootOutput* o);

bool OutputIsFinite(const CharacterOutput& out);
// The animated pose, unweighted.
void FallBackToAnimation(const FootInput& foot, FootOutput* o);

}  // namespace footfall::core::stage

#include "server/core/solver.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <glm/geometric.hpp>
#include <limits>
#include <new>
#include <span>
#include <type_traits>
#include <vector>

#include "server/core/continuity.h"
#include "server/core/conventions.h"
#include "server/core/foot_lock.h"
#include "server/core/foot_rotation.h"
#include "server/core/solver_stages.h"

// The stages of the solver (solver_stages.h), then the ceiling rule and SolveCharacter, which
// runs the stages in order. One translation unit, so that the stages inline into it as when
// they were one function.
namespace footfall::core::stage {
namespace {

constexpr float kPi = 3.14159265358979323846f;
constexpr float kRadPerDeg = kPi / 180.0f;
constexpr glm::vec3 kDown{0.0f, -1.0f, 0.0f};
constexpr float kNoCeiling = std::numeric_limits<float>::infinity();

// The capsule rays start at least this far above the tallest climbable step.
constexpr float kBodyStartMargin_m = 0.05f;
// No step probe below this horizontal speed: there is no "ahead".
constexpr float kMinStepProbeSpeed_mps = 0.05f;
// Plant prediction: a foot descending slower than this is not yet landing (use the default).
constexpr float kMinDescentSpeed_mps = 0.05f;
constexpr float kDefaultDescentSpeed_mps = 0.5f;
constexpr float kMaxPlantTime_s = 1.0f;

// A heel lift below this (sine of ~0.3 degrees, 1 mm at the heel) is a flat foot.
constexpr float kMinHeelLiftSin = 0.005f;

// The pelvis comes down this much more than a given hip strictly needs, so that its smoothing
// leaves the reach clamp little to do, meters.
constexpr float kReachMargin_m = 0.005f;

// A leg that cannot reach its planted target rolls onto an end of its sole first
// (RollOntoSoleEnd), at most this far.
constexpr float kMaxToeRoll_rad = 60.0f * kRadPerDeg;

// A settling foot this close above its goal has settled (FootState::settling), meters.
constexpr float kSettledGap_m = 1e-4f;
// A settling foot's height over its goal decays with this time constant, seconds.
constexpr float kSettleTime_s = 0.005f;

// An animated sole point this far under the ground is in it (weight 1 at once), meters.
constexpr float kPenetrationSlack_m = 0.005f;

glm::vec3 Horizontal(const glm::vec3& v) { return {v.x, 0.0f, v.z}; }

GroundRay DownRay(const glm::vec3& at, float top_y, float length_m, uint32_t mask) {
  GroundRay ray;
  ray.origin = glm::vec3(at.x, top_y, at.z);
  ray.direction = kDown;
  ray.max_distance_m = length_m;
  ray.layer_mask = mask;
  return ray;
}

// The capsule rays' top, world Y, and length, meters.
float BodyStart(const SolverSettings& settings) {
  return std::max(settings.ray_start_above_m, settings.step_max_height_m + kBodyStartMargin_m);
}

// True when an animated sole point, moved down by `drop_m` (the pelvis offset, <= 0), lies more
// than kPenetrationSlack_m under the plane fitted under the foot this frame.
bool AnimatedFootUnderGround(const FootWork& w, float drop_m) {
  if (!w.has_ground_plane) return false;
  for (const glm::vec3& p : w.sole_points) {
    const glm::vec3 moved(p.x, p.y + drop_m, p.z);
    if (PlaneHeightAt(w.ground_point, w.ground_normal, moved) - moved.y > kPenetrationSlack_m) {
      return true;
    }
  }
  return false;
}

ContactPoints AnimatedSolePoints(const FootInput& foot, const SolverSettings& settings) {
  const glm::quat& r = foot.ankle_rotation;
  const glm::vec3 up = r * kFootUpLocal;
  ContactPoints p;
  p[0] = foot.ankle_position +
         r * glm::vec3(0.0f, -settings.foot_height_m, -settings.probe_heel_offset_m);
  p[1] = foot.toe_position.has_value() ? *foot.toe_position - up * settings.toe_height_m
                                       : foot.ankle_position - up * settings.foot_height_m;
  p[2] = foot.ankle_position +
         r * glm::vec3(0.0f, -settings.foot_height_m, settings.probe_ball_offset_m);
  return p;
}

// The ankle target for a reference-joint target and a final foot rotation: the ankle itself for
// the ankle algorithm; for toes the toe base target carries the ankle by the animated
// ankle-to-toe vector turned by the correction (seed III-C).
glm::vec3 AnkleFromReference(const FootWork& w, const FootInput& foot, const glm::vec3& reference,
                             const glm::quat& rotation) {
  if (!w.toes) return reference;
  const glm::quat delta = rotation * glm::conjugate(foot.ankle_rotation);  // unit: the inverse
  return reference - delta * (*foot.toe_position - foot.ankle_position);
}

// The animation's heel lift (toes algorithm only; the ankle algorithm pivots about the ankle,
// where lifting the heel would sink the toes): the animated foot's toes-down pitch from the
// horizontal, about the foot's local +X. It is added on top of the ground rotation, so that at
// toe-off the foot rolls over the front of its sole as the animation does (AnkleTarget) instead
// of being held flat (which pulls the ankle back and down, out of the leg's reach).
glm::quat HeelLift(const FootWork& w, const FootInput& foot) {
  if (!w.toes) return glm::quat(1.0f, 0, 0, 0);
  const float forward_y = (foot.ankle_rotation * kFootForwardLocal).y;
  if (-forward_y <= kMinHeelLiftSin) return glm::quat(1.0f, 0, 0, 0);  // a flat foot
  return glm::angleAxis(std::asin(std::min(-forward_y, 1.0f)), kFootLateralLocal);
}

// How far the hip at `hip` must come down (>= 0, meters) for an ankle target `target` to lie
// within `reach` of it; straight down, the whole height difference when the target is farther
// than `reach` sideways.
float DropToReach(const glm::vec3& hip, const glm::vec3& target, float reach) {
  const glm::vec3 d = target - hip;
  const float side2 = d.x * d.x + d.z * d.z;
  const float below = -d.y;
  if (side2 >= reach * reach) return std::max(0.0f, below);
  return std::max(0.0f, below - std::sqrt(reach * reach - side2));
}

// The smallest roll (radians in [0, max_rad], heel up, about the world axis `axis` through
// `pivot`) that brings `ankle` within `reach` of `hip`; when none does, the roll in that range
// that brings it closest (so the answer is continuous as the reach is lost): 0 when a heel-up
// roll only takes the ankle farther (a hip behind the foot). The rolled ankle's squared distance
// to the hip is C + A cos(t) + B sin(t) = C + M cos(t - phi): closed form.
float RollToReach(const glm::vec3& hip, const glm::vec3& pivot, const glm::vec3& ankle,
                  const glm::vec3& axis, float reach, float max_rad) {
  const glm::vec3 v = ankle - pivot, d = pivot - hip;
  const float av = glm::dot(axis, v), ad = glm::dot(axis, d);
  const float a = 2.0f * (glm::dot(v, d) - av * ad);
  const float b = 2.0f * glm::dot(glm::cross(axis, v), d);
  const float c = glm::dot(v, v) + glm::dot(d, d) + 2.0f * av * ad;
  const float m = std::sqrt(a * a + b * b);
  if (b >= 0.0f || m <= 1e-9f) return 0.0f;  // heel-up does not bring it closer
  const auto wrap = [](float t) {            // into [0, 2 pi)
    t = std::fmod(t, 2.0f * kPi);
    return t < 0.0f ? t + 2.0f * kPi : t;
  };
  const float phi = std::atan2(b, a);     // in (-pi, 0): the distance falls from t = 0
  const float closest = wrap(phi + kPi);  // in (0, pi)
  const float g = (reach * reach - c) / m;
  float roll = closest;  // no roll brings it within reach
  if (g > -1.0f) {       // the first crossing, before the closest
    const float spread = std::acos(std::min(g, 1.0f));
    roll = std::min(wrap(phi + spread), wrap(phi - spread));
  }
  return std::min(roll, max_rad);
}

// A planted foot whose ankle lies beyond the leg's reach rolls onto one end of its sole, as a leg
// does landing a long stride (onto the heel) or leaving it (onto the toes): the end the animation
// keeps lowest (its heel when it points the toes up, as at heel strike, else the front), the other
// when rolling about that one does not bring the ankle toward the hip. The front end is the
// footprint's (probe_ball_offset_m ahead of the ankle, on the sole: the point the animation's own
// heel lift rolls over, AnkleTarget), the heel end probe_heel_offset_m behind. The pivot stays
// where it was and nothing sinks, until the ankle is within reach or the roll reaches
// kMaxToeRoll_rad.
void RollOntoSoleEnd(const SolverSettings& settings, const FootInput& foot, const glm::vec3& hip,
                     float reach, FootAnswer* answer) {
  const glm::vec3 lateral = answer->rotation * kFootLateralLocal;
  const glm::vec3 front(0.0f, -settings.foot_height_m, settings.probe_ball_offset_m);
  const glm::vec3 heel(0.0f, -settings.foot_height_m, -settings.probe_heel_offset_m);
  const bool heel_first = (foot.ankle_rotation * kFootForwardLocal).y > 0.0f;  // toes up
  glm::vec3 axis =
      heel_first ? -lateral : lateral;  // toes up about the heel, heel up about the front
  glm::vec3 pivot = answer->position + answer->rotation * (heel_first ? heel : front);
  float roll = RollToReach(hip, pivot, answer->position, axis, reach, kMaxToeRoll_rad);
  if (roll <= 0.0f) {  // the other end
    axis = -axis;
    pivot = answer->position + answer->rotation * (heel_first ? front : heel);
    roll = RollToReach(hip, pivot, answer->position, axis, reach, kMaxToeRoll_rad);
  }
  const glm::quat turn = glm::angleAxis(roll, axis);
  answer->rotation = glm::normalize(turn * answer->rotation);
  answer->position = pivot + turn * (answer->position - pivot);
}

// SmoothFoot's position part: the goal's change less the animation's own travel (`carry` of it;
// none while pinned) is chased critically damped, rate-limited while planted, never under the
// goal. Returns the smoothed reference target.
glm::vec3 SmoothReference(const SolverSettings& settings, const FrameClock& clock,
                          const FootWork& w, float carry, const FootState& fs,
                          glm::vec3* position_rate) {
  const glm::vec3 carried = carry * Horizontal(w.reference - fs.previous_reference);
  const glm::vec3 goal_step = w.goal_reference - (fs.goal_position + carried);
  const glm::vec3 residual_before = fs.smoothed_position - fs.goal_position;
  glm::vec3 residual = residual_before;
  *position_rate = fs.smoothed_velocity_mps;
  FollowLinearGoal(residual, *position_rate, goal_step, clock.spring);
  if (w.contact >= kPlantedContact) {
    // Rate limit while planted: the output moves (beyond the carried animation) at most
    // planted_max_speed_mps toward its goal.
    // A foot planted where the engine showed it (PlantWhereSeen) settles down onto the goal
    // within about kSettleTime_s, whatever the rate limit: it must not float while it settles.
    glm::vec3 move = residual - residual_before + goal_step;
    const float above_m = residual_before.y - goal_step.y;  // last output over this goal
    const bool settling = fs.settling && above_m > 0.0f;
    if (settling) move.y = 0.0f;
    const float max_step = settings.planted_max_speed_mps * clock.dt_s;
    const float move_length = glm::length(move);
    if (move_length > max_step) {
      const glm::vec3 limited = move * (max_step / move_length);
      residual = residual_before - goal_step + limited;
      *position_rate = limited / clock.dt_s;
    }
    if (settling) {
      residual.y = above_m * std::exp(-clock.dt_s / kSettleTime_s);
      position_rate->y = (residual.y - above_m) / clock.dt_s;
    }
  }
  // Never under the goal: the goal stands on the ground (or is the animation), so a lagging
  // output below it is a foot in the ground. Rising out of it is never smoothed or limited.
  if (residual.y < 0.0f) {
    residual.y = 0.0f;
    position_rate->y = std::max(position_rate->y, 0.0f);
  }
  return w.goal_reference + residual;
}

// SmoothFoot's rotation part: the ground rotation follows its goal, the animated heading's turn
// since the last frame (`carry` of it) carried.
glm::quat SmoothGroundRotation(const FrameClock& clock, const FootWork& w, float carry,
                               const FootState& fs, glm::vec3* rotation_rate) {
  const glm::vec3 previous_forward = FlatForward(fs.previous_rotation, w.flat_forward);
  const float turn = std::atan2(glm::cross(previous_forward, w.flat_forward).y,
                                glm::dot(previous_forward, w.flat_forward));  // about +Y, rad
  const glm::quat carry_turn =
      turn != 0.0f ? glm::angleAxis(carry * turn, kUp) : glm::quat(1.0f, 0, 0, 0);
  const glm::quat goal_carried = carry_turn * fs.goal_rotation;
  glm::vec3 rotation_residual =
      RotationVector(carry_turn * fs.smoothed_rotation * glm::inverse(goal_carried));
  const glm::vec3 rotation_step =
      RotationVector(w.goal_ground_rotation * glm::inverse(goal_carried));
  *rotation_rate = fs.smoothed_angular_velocity_rps;
  FollowLinearGoal(rotation_residual, *rotation_rate, rotation_step, clock.spring);
  return glm::normalize(QuatFromRotationVector(rotation_residual) * w.goal_ground_rotation);
}

// A foot that plants stops where it is: the pin moves to the smoothed output (horizontally, at
// the ground's height there, and its heading), so a residual left from the swing does not slide
// or turn the planted foot to the goal. The height still settles onto the ground. The pin keeps
// the ground's tilt (a lagging tilt on curved ground would sink the heel or the toes for the
// whole stance).
void MovePinToOutput(FootState* fs, FootWork* w, FootAnswer* a) {
  glm::vec3 pin(a->reference.x, w->goal_reference.y, a->reference.z);
  if (w->has_ground_plane) {  // the ground's height there, from the plane under the foot
    pin.y += PlaneHeightAt(w->ground_point, w->ground_normal, pin) -
             PlaneHeightAt(w->ground_point, w->ground_normal, w->goal_reference);
  }
  fs->lock_position = w->goal_reference = pin;
  a->reference.y = std::max(a->reference.y, pin.y);  // reference.xz is the pin's already
  a->position_rate_mps.x = a->position_rate_mps.z = 0.0f;
  fs->lock_rotation = w->goal_ground_rotation = GroundAlignedRotation(
      w->goal_ground_rotation * kUp, FlatForward(a->ground_rotation, w->flat_forward));
  a->ground_rotation = w->goal_ground_rotation;
  a->rotation_rate_rps = glm::vec3(0.0f);
}

// 0 when every component is finite, else NaN (OutputIsFinite).
float Zeroed(const glm::vec3& v) { return v.x * 0.0f + v.y * 0.0f + v.z * 0.0f; }
float Zeroed(const glm::quat& q) { return q.x * 0.0f + q.y * 0.0f + q.z * 0.0f + q.w * 0.0f; }

}  // namespace

FrameClock BeginFrame(const SolverSettings& settings, const CharacterInput& input,
                      CharacterState* state) {
  FrameClock clock;
  if (state != nullptr) {
    const size_t foot_count = input.feet.size();
    if (state->feet.size() != foot_count) ResetCharacterState(foot_count, state);
    const Continuity continuity = CheckContinuity(*state, input);
    if (continuity.reset) ResetCharacterState(foot_count, state);
    clock.stateful = true;
    clock.continuous = continuity.continuous;
    clock.dt_s = continuity.dt_s;
  }
  clock.smoothing = clock.stateful && clock.continuous && settings.smoothing_hz > 0.0f;
  clock.spring = MakeSpringStep(SpringOmega(settings.smoothing_hz), clock.dt_s);
  return clock;
}

CharacterPlan PlanCharacter(const SolverSettings& settings, const CharacterInput& input) {
  CharacterPlan p;
  p.layout = MakeFootprintLayout(settings.probe_count, settings.probe_heel_offset_m,
                                 settings.probe_ball_offset_m, settings.probe_side_offset_m);
  p.probes = p.layout.count;
  p.body_rays = p.probes == 1 ? 1 : 5;
  p.ik_view = settings.ik_layer_mask != settings.body_layer_mask;
  p.velocity_h = Horizontal(input.root_velocity_mps);
  p.speed_h_mps = glm::length(p.velocity_h);
  p.look_ahead = p.speed_h_mps >= kMinStepProbeSpeed_mps;
  const size_t foot_count = input.feet.size();
  p.body_base = foot_count * p.probes;
  p.ik_view_base = p.body_base + p.body_rays;
  p.ahead_index = p.ik_view_base + (p.ik_view ? p.body_rays : 0);
  p.ray_count = p.ahead_index + (p.look_ahead ? 1 : 0);
  p.plant_base = p.ray_count;
  p.gather_base = p.plant_base + foot_count;
  p.capacity = p.gather_base + p.ray_count;
  p.root_forward = FlatForward(input.root_rotation, kFootForwardLocal);
  p.root_lateral = glm::cross(kUp, p.root_forward);
  p.foot_ray_length_m = settings.ray_start_above_m + settings.ray_length_below_m;
  p.cos_max_tilt = std::cos(settings.max_foot_angle_deg * kRadPerDeg);
  p.sin_max_tilt = std::sin(settings.max_foot_angle_deg * kRadPerDeg);
  return p;
}

void AimFootRays(const SolverSettings& settings, const CharacterPlan& plan, const FootInput& foot,
                 FootWork* w, std::span<GroundRay> rays, std::span<float> max_y) {
  *w = FootWork{};
  w->toes = settings.algorithm == Algorithm::kToes && foot.toe_position.has_value();
  w->reference = w->toes ? *foot.toe_position : foot.ankle_position;
  w->joint_height_m = w->toes ? settings.toe_height_m : settings.foot_height_m;
  w->animated_sole_y = w->reference.y - w->joint_height_m;
  w->flat_forward = FlatForward(foot.ankle_rotation, plan.root_forward);
  w->flat_lateral = glm::cross(kUp, w->flat_forward);
  for (size_t k = 0; k < plan.probes; ++k) {
    // The reference ray under the reference joint; the footprint around the ankle.
    const glm::vec2 offset = plan.layout.offsets_m[k];
    const glm::vec3 at =
        k == 0 && plan.layout.has_reference_ray
            ? w->reference
            : foot.ankle_position + w->flat_forward * offset.x + w->flat_lateral * offset.y;
    rays[k] = DownRay(at, w->reference.y + settings.ray_start_above_m, plan.foot_ray_length_m,
                      settings.ik_layer_mask);
    max_y[k] = w->animated_sole_y + settings.step_max_height_m;
  }
}

void AimBodyRays(const SolverSettings& settings, const CharacterPlan& plan,
                 const CharacterInput& input, std::span<GroundRay> rays, std::span<float> max_y) {
  const float body_start = BodyStart(settings);
  const float body_top = input.root_position.y + body_start;
  const float body_length = body_start + settings.ray_length_below_m;
  const float body_ceiling = input.root_position.y + settings.step_max_height_m;
  const glm::vec3 body_offsets[5] = {glm::vec3(0.0f), plan.root_forward, -plan.root_forward,
                                     plan.root_lateral, -plan.root_lateral};
  for (size_t k = 0; k < plan.body_rays; ++k) {
    const glm::vec3 at = input.root_position + body_offsets[k] * settings.capsule_radius_m;
    rays[plan.body_base + k] = DownRay(at, body_top, body_length, settings.body_layer_mask);
    max_y[plan.body_base + k] = body_ceiling;
    if (plan.ik_view) {
      rays[plan.ik_view_base + k] = DownRay(at, body_top, body_length, settings.ik_layer_mask);
      max_y[plan.ik_view_base + k] = body_ceiling;
    }
  }
  if (plan.look_ahead) {
    const float distance =
        std::max(settings.capsule_radius_m, plan.speed_h_mps * settings.step_look_ahead_s);
    const glm::vec3 at = input.root_position + plan.velocity_h * (distance / plan.speed_h_mps);
    rays[plan.ahead_index] = DownRay(at, body_top, body_length, settings.body_layer_mask);
    max_y[plan.ahead_index] = kNoCeiling;  // a rise above step_max_height_m is a wall, reported
  }
}

void SolveGroundProbe(const SolverSettings& settings, const CharacterInput& input,
                      std::span<const GroundHit> body, std::span<const GroundHit> ik_view,
                      const GroundHit* ahead, GroundProbe* probe) {
  *probe = GroundProbe{};
  const SupportPlane support =
      FitSupportPlane(body, input.root_position, settings.step_min_height_m, 0);
  if (!support.found) return;
  probe->grounded = true;
  const GroundHit& center = body[0];
  probe->ground_height_m = center.hit ? center.point.y : support.point.y;
  probe->ground_layer = center.hit ? center.layer : support.layer;

  glm::vec3 fit_point, fit_normal;
  if (body.size() >= 3 && FitLeastSquaresPlane(body, &fit_point, &fit_normal)) {
    probe->ground_normal = fit_normal;
  } else {
    probe->ground_normal = center.hit ? center.normal : support.normal;
  }
  probe->slope_deg = std::acos(std::clamp(probe->ground_normal.y, -1.0f, 1.0f)) / kRadPerDeg;

  bool risers = support.other_surfaces;
  if (!ik_view.empty()) {
    const SupportPlane feet_view =
        FitSupportPlane(ik_view, input.root_position, settings.step_min_height_m, 0);
    risers = risers || feet_view.other_surfaces;
    if (ik_view[0].hit && center.hit &&
        glm::dot(ik_view[0].normal, center.normal) < std::cos(kFlatMaxSlopeDeg * kRadPerDeg)) {
      risers = true;  // one ray each: the foot layers' surface is not the body layers'
    }
  }

  if (ahead != nullptr && ahead->hit) {
    glm::vec3 base_point = center.hit ? center.point : support.point;
    glm::vec3 base_normal = center.hit ? center.normal : support.normal;
    if (base_normal.y < kMinSupportNormalY) base_normal = kUp;
    const float rise = ahead->point.y - PlaneHeightAt(base_point, base_normal, ahead->point);
    probe->step_height_m = rise;
    probe->step_ahead = rise > settings.step_min_height_m;
    probe->step_climbable = probe->step_ahead && rise < settings.step_max_height_m;
  }

  if (risers || probe->step_climbable) {
    probe->surface = SurfaceClass::kStairs;
  } else if (probe->slope_deg >= kFlatMaxSlopeDeg) {
    probe->surface = SurfaceClass::kSlope;
  } else {
    probe->surface = SurfaceClass::kFlat;
  }
}

float AnimationFloor(const CharacterInput& input, const GroundProbe& probe,
                     std::span<const GroundHit> body) {
  const float root_y = input.root_position.y;
  if (!probe.grounded) return root_y;
  float body_top = -std::numeric_limits<float>::infinity();
  for (const GroundHit& hit : body) {
    if (hit.hit) body_top = std::max(body_top, hit.point.y);
  }
  return root_y > body_top + kAirborneHeight_m ? body_top : root_y;
}

void FitFootprint(const SolverSettings& settings, const CharacterPlan& plan, const FootInput& foot,
                  std::span<const GroundHit> foot_hits, FootWork* w, FootOutput* o) {
  const FootprintLayout& layout = plan.layout;
  const SupportPlane support =
      FitSupportPlane(foot_hits, w->reference, settings.step_min_height_m,
                      layout.has_reference_ray ? 0 : -1, layout.center_line_mask);
  w->grounded =
      support.found && (layout.has_reference_ray ? foot_hits[0].hit : support.hit_count >= 2);
  o->grounded = w->grounded;
  w->heel_lift = HeelLift(*w, foot);
  if (w->grounded) {
    const glm::vec3 up = ClampTilt(support.normal, plan.cos_max_tilt, plan.sin_max_tilt);
    w->live_ground_rotation = GroundAlignedRotation(up, w->flat_forward);
    w->live_reference = support.point + up * w->joint_height_m;
    w->has_ground_plane = true;
    w->ground_point = support.point;
    w->ground_normal = support.normal;
    w->sole_height_m = w->animated_sole_y - support.point.y;
    o->ground_point = support.point;
    o->ground_normal = support.normal;
    o->ground_layer = support.layer;
    o->ground_part_id = support.part_id;  // its motion: ReadGroundMotion
  } else {
    w->live_reference = w->reference;
    // With the lift composed on top (FootGoal), the animated rotation.
    w->live_ground_rotation = foot.ankle_rotation * glm::conjugate(w->heel_lift);
    w->sole_height_m = std::numeric_limits<float>::infinity();
    o->ground_point = w->reference - kUp * w->joint_height_m;
    o->ground_normal = kUp;
  }
}

namespace {

// The rigid motion of a part from where it stood (`position`, `rotation`) to `now`.
struct RigidDelta {
  glm::quat rotation{1.0f, 0, 0, 0};
  glm::vec3 from{0.0f};
  glm::vec3 to{0.0f};
  glm::vec3 Point(const glm::vec3& p) const { return to + rotation * (p - from); }
  glm::quat Rotation(const glm::quat& q) const { return glm::normalize(rotation * q); }
};

void CarryFootState(const RigidDelta& d, FootState* fs) {
  fs->lock_position = d.Point(fs->lock_position);
  fs->lock_rotation = d.Rotation(fs->lock_rotation);
  fs->lock_animated_reference = d.Point(fs->lock_animated_reference);
  fs->release_position = d.Point(fs->release_position);
  fs->release_rotation = d.Rotation(fs->release_rotation);
  fs->smoothed_position = d.Point(fs->smoothed_position);
  fs->smoothed_velocity_mps = d.rotation * fs->smoothed_velocity_mps;
  fs->smoothed_rotation = d.Rotation(fs->smoothed_rotation);
  fs->smoothed_angular_velocity_rps = d.rotation * fs->smoothed_angular_velocity_rps;
  fs->goal_position = d.Point(fs->goal_position);
  fs->goal_rotation = d.Rotation(fs->goal_rotation);
  fs->previous_ankle = d.Point(fs->previous_ankle);
  fs->previous_reference = d.Point(fs->previous_reference);
  fs->previous_rotation = d.Rotation(fs->previous_rotation);
  for (glm::vec3& p : fs->previous_sole) p = d.Point(p);
  for (glm::vec3& p : fs->before_sole) p = d.Point(p);
}

}  // namespace

void ReadGroundMotion(const GroundQuery& ground, FootWork* w, FootOutput* o) {
  if (o->ground_part_id == 0) return;  // static ground: no lookup, no velocity
  w->ground_part = ground.FindPart(o->ground_part_id);
  if (w->ground_part == nullptr) {
    o->ground_part_id = 0;
    return;
  }
  o->ground_velocity_mps = w->ground_part->PointVelocity(o->ground_point);
}

void RideGround(const GroundQuery& ground, FootState* fs, FootWork* w) {
  w->ride_velocity_mps = glm::vec3(0.0f);
  if (fs == nullptr || fs->ride_part_id == 0) return;
  const PartMotion* now = ground.FindPart(fs->ride_part_id);
  if (now == nullptr) {
    fs->ride_part_id = 0;
    return;
  }
  if (fs->initialized) {
    RigidDelta d;
    d.rotation = glm::normalize(now->rotation * glm::conjugate(fs->ride_rotation));
    d.from = fs->ride_position;
    d.to = now->position;
    CarryFootState(d, fs);
  }
  fs->ride_position = now->position;
  fs->ride_rotation = now->rotation;
  w->ride_velocity_mps = now->PointVelocity(w->reference);
}

void StoreRide(const FootWork& w, FootState* fs) {
  // A pinned foot keeps the ground it was locked on (RideGround keeps its pose current).
  if (w.locked && !w.lock_taken) return;
  const PartMotion* part = w.grounded ? w.ground_part : nullptr;
  fs->ride_part_id = part != nullptr ? part->part_id : 0;
  if (part != nullptr) {
    fs->ride_position = part->position;
    fs->ride_rotation = part->rotation;
  }
}

void ReadFootHistory(const FrameClock& clock, const CharacterInput& input, const FootInput& foot,
                     const FootState* fs, FootWork* w) {
  w->history = clock.continuous && fs != nullptr && fs->initialized;
  if (!w->history) return;
  // The reference joint's speed over the last frame (the lock's stillness test), less the root's
  // vertical velocity (a planted foot carried up a slope by the character controller rises with
  // the root).
  // On a part (RideGround) the history was carried with it: speeds relative to the part, and the
  // root's vertical velocity less the part's.
  const glm::vec3 velocity = (w->reference - fs->previous_reference) / clock.dt_s;
  const float root_vy = input.root_velocity_mps.y - w->ride_velocity_mps.y;
  w->reference_speed_mps = glm::length(velocity - glm::vec3(0.0f, root_vy, 0.0f));
  w->vertical_speed_mps = (foot.ankle_position.y - fs->previous_ankle.y) / clock.dt_s;
}

void HoldDerivedContact(float dt_s, FootState* fs, float* contact) {
  if (*contact >= 0.5f) {
    fs->derived_planted = true;
    fs->derived_gap_s = 0.0f;
    *contact = 1.0f;
    return;
  }
  if (!fs->derived_planted) return;
  fs->derived_gap_s += dt_s;
  if (dt_s > 0.0f && fs->derived_gap_s < kMaxContactGap_s) {
    *contact = 1.0f;
  } else {
    fs->derived_planted = false;
  }
}

void FootContact(const SolverSettings& settings, const FrameClock& clock,
                 const CharacterInput& input, const FootInput& foot, float floor_y, FootState* fs,
                 FootWork* w) {
  w->sole_points = AnimatedSolePoints(foot, settings);
  if (foot.contact_weight.has_value()) {
    w->contact_given = true;
    w->contact = std::clamp(*foot.contact_weight, 0.0f, 1.0f);
    return;
  }
  if (!w->grounded) {
    w->contact = 0.0f;
    return;
  }
  // Against the animation's own floor, never the level's ground: a foot the animation plants is
  // in contact over a dip, a lower tread or a falling slope alike.
  const bool two_back = w->history && fs->before_dt_s > 0.0f;
  w->contact =
      DerivedFootContact(w->sole_points, w->history ? &fs->previous_sole : nullptr, clock.dt_s,
                         two_back ? &fs->before_sole : nullptr, two_back ? fs->before_dt_s : 0.0f,
                         std::abs(input.root_velocity_mps.y), floor_y, settings);
  if (fs != nullptr) HoldDerivedContact(w->history ? clock.dt_s : 0.0f, fs, &w->contact);
}

void PlantWhereSeen(const FrameClock& clock, const FootWork& w, const glm::vec3& last_pelvis_offset,
                    FootState* fs) {
  if (!clock.smoothing || !w.history || fs == nullptr) return;
  if (w.contact_given || w.contact < kPlantedContact || !(fs->smoothed_weight < 1.0f)) return;
  const float seen = fs->smoothed_weight;
  const glm::vec3 animated = fs->previous_reference + last_pelvis_offset;
  fs->smoothed_position = glm::mix(animated, fs->smoothed_position, seen);
  fs->smoothed_velocity_mps = glm::vec3(0.0f);
  // The animation's ground rotation: its rotation less this frame's heel lift (FootGoal adds it).
  const glm::quat animated_ground = fs->previous_rotation * glm::conjugate(w.heel_lift);
  fs->smoothed_rotation = glm::normalize(glm::slerp(animated_ground, fs->smoothed_rotation, seen));
  fs->smoothed_angular_velocity_rps = glm::vec3(0.0f);
  fs->smoothed_weight = fs->weight_goal = 1.0f;
  fs->weight_velocity_per_s = 0.0f;
  fs->settling = true;
}

void LockFoot(const SolverSettings& settings, const FrameClock& clock, FootState* fs, FootWork* w) {
  w->goal_reference = w->live_reference;
  w->goal_ground_rotation = w->live_ground_rotation;
  if (fs == nullptr) return;
  FootLockInput lock_input;
  lock_input.grounded = w->grounded;
  lock_input.contact = w->contact;
  lock_input.animated_reference = w->reference;
  lock_input.reference_speed_mps = w->reference_speed_mps;
  lock_input.live_position = w->live_reference;
  lock_input.live_rotation = w->live_ground_rotation;
  lock_input.dt_s = w->history ? clock.dt_s : 0.0f;
  const FootLockResult lock = StepFootLock(settings, lock_input, fs);
  w->goal_reference = lock.goal_position;
  w->goal_ground_rotation = lock.goal_rotation;
  w->pin_fraction = lock.pin_fraction;
  w->locked = lock.locked;
  w->lock_taken = lock.taken;
}

glm::vec3 AnkleTarget(const FootWork& w, const FootInput& foot, const SolverSettings& settings,
                      const glm::vec3& reference, const glm::quat& ground_rotation,
                      const glm::quat& rotation) {
  // A rigid sole whose heel the animation lifts rolls over the front end of its footprint
  // (probe_ball_offset_m ahead of the ankle, on the sole): that point stays where the flat foot
  // put it, on the ground, and the ankle rises about it. Without a lift, or with no ground under
  // the foot (the animation's own rotation), the ankle of AnkleFromReference.
  if (!w.has_ground_plane || w.heel_lift.w >= 1.0f) {
    return AnkleFromReference(w, foot, reference, rotation);
  }
  const glm::vec3 front_local(0.0f, -settings.foot_height_m, settings.probe_ball_offset_m);
  const glm::vec3 flat_ankle = AnkleFromReference(w, foot, reference, ground_rotation);
  const glm::vec3 front = flat_ankle + ground_rotation * front_local;
  return front - rotation * front_local;
}

void FootGoal(const SolverSettings& settings, const FootInput& foot, FootWork* w) {
  w->goal_rotation = glm::normalize(w->goal_ground_rotation * w->heel_lift);
  w->goal_position =
      AnkleTarget(*w, foot, settings, w->goal_reference, w->goal_ground_rotation, w->goal_rotation);
  w->ground_factor = w->pin_fraction + (1.0f - w->pin_fraction) * (w->grounded ? 1.0f : 0.0f);
  w->base_weight = w->contact * w->ground_factor;
}

float LegReach(const FootInput& foot, const SolverSettings& settings) {
  return foot.leg_length_m.value_or(settings.leg_length_m - settings.foot_height_m);
}

float PelvisTarget(const SolverSettings& settings, std::span<const FootWork> work,
                   std::span<const FootInput> feet) {
  if (!settings.pelvis) return 0.0f;
  float need = 0.0f;
  for (size_t i = 0; i < work.size(); ++i) {
    // The leg keeps the bend the animation gave it: the goal's drop below the animated ankle.
    float drop = feet[i].ankle_position.y - work[i].goal_position.y;
    if (feet[i].hip_position.has_value()) {
      drop = std::max(drop, DropToReach(*feet[i].hip_position, work[i].goal_position,
                                        LegReach(feet[i], settings) - kReachMargin_m));
    }
    need = std::max(need, work[i].base_weight * std::max(0.0f, drop));
  }
  return -std::min(need, settings.pelvis_max_offset_m);
}

float SmoothPelvis(const SolverSettings& settings, const FrameClock& clock, float target_m,
                   CharacterState* state) {
  if (state == nullptr) return target_m;
  float pelvis_y = target_m;
  float velocity = 0.0f;
  if (clock.continuous) {
    const float previous = state->pelvis_offset.y;
    if (settings.smoothing_hz > 0.0f) {
      float residual = previous - state->pelvis_goal_m;
      velocity = state->pelvis_velocity_mps.y;
      FollowLinearGoal(residual, velocity, target_m - state->pelvis_goal_m, clock.spring);
      pelvis_y = target_m + residual;
    }
    const float max_step = settings.pelvis_max_speed_mps * clock.dt_s;
    if (std::abs(pelvis_y - previous) > max_step) {
      pelvis_y = previous + std::copysign(max_step, pelvis_y - previous);
      velocity = (pelvis_y - previous) / clock.dt_s;
    }
    pelvis_y = std::clamp(pelvis_y, -settings.pelvis_max_offset_m, 0.0f);
  }
  state->pelvis_offset = glm::vec3(0.0f, pelvis_y, 0.0f);
  state->pelvis_velocity_mps = glm::vec3(0.0f, velocity, 0.0f);
  state->pelvis_goal_m = target_m;
  return pelvis_y;
}

FootAnswer SmoothFoot(const SolverSettings& settings, const FrameClock& clock,
                      const FootInput& foot, FootState* fs, FootWork* w) {
  FootAnswer a;
  a.reference = w->goal_reference;
  a.ground_rotation = w->goal_ground_rotation;
  a.smoothed = clock.smoothing && w->history;
  if (!a.smoothed) {  // the goal of FootGoal
    a.position = w->goal_position;
    a.rotation = w->goal_rotation;
    return a;
  }
  // Smoothing works on the reference joint's target and the ground rotation (what jumps when the
  // ground or a pin changes); the animation's heel lift is composed on afterwards, so that a
  // toe-off is never lagged or rate-limited. The animation's own motion (horizontal travel and
  // turning; none while pinned) carries the output and the previous goal alike: what remains of
  // the goal's change is a jump the animation did not make (new ground, a lock, a release).
  const float carry = 1.0f - w->pin_fraction;
  a.reference = SmoothReference(settings, clock, *w, carry, *fs, &a.position_rate_mps);
  a.ground_rotation = SmoothGroundRotation(clock, *w, carry, *fs, &a.rotation_rate_rps);
  if (w->lock_taken) MovePinToOutput(fs, w, &a);
  a.rotation = glm::normalize(a.ground_rotation * w->heel_lift);
  a.position = AnkleTarget(*w, foot, settings, a.reference, a.ground_rotation, a.rotation);
  return a;
}

float LimitReach(const SolverSettings& settings, const FootInput& foot, const FootWork& w,
                 const glm::vec3& pelvis_offset, const glm::vec3& hip, FootAnswer* answer) {
  if (foot.hip_position.has_value() && settings.pelvis) {
    // The leg's reach is known and the pelvis brings the hip down to the feet: the target never
    // lies beyond the reach. A planted foot out of reach first rolls onto an end of its sole;
    // what the roll cannot take, the target gives up vertically (it lifts off the ground where it
    // stands: no sliding, never into the ground), toward the hip only when even straight under
    // it the leg is too short. Without the pelvis a pinned foot would slide to stay in reach; the
    // taper below lets the IK stop it a little short instead.
    const glm::vec3 leg_hip = *foot.hip_position + pelvis_offset;
    const float reach = LegReach(foot, settings);
    if (w.has_ground_plane && glm::distance(leg_hip, answer->position) > reach) {
      RollOntoSoleEnd(settings, foot, leg_hip, reach, answer);
    }
    const glm::vec3 from_hip = answer->position - leg_hip;
    const float distance = glm::length(from_hip);
    const float side2 = from_hip.x * from_hip.x + from_hip.z * from_hip.z;
    if (distance > reach && side2 < reach * reach) {
      answer->position.y = leg_hip.y + std::copysign(std::sqrt(reach * reach - side2), from_hip.y);
    } else if (distance > reach) {
      answer->position = leg_hip + from_hip * (reach / distance);
    }
    return w.ground_factor;
  }
  const glm::vec3 blended = glm::mix(foot.ankle_position, answer->position, w.base_weight);
  return w.ground_factor * ReachWeight(hip, blended, foot.ankle_position, settings);
}

FootWeight WeighFoot(const FrameClock& clock, const FootWork& w, const FootState* fs, bool smoothed,
                     float ground_factor, float pelvis_y_m) {
  FootWeight r;
  r.target = w.contact_given ? ground_factor : w.contact * ground_factor;
  r.smoothed = r.target;
  if (smoothed) {
    float residual = fs->smoothed_weight - fs->weight_goal;
    r.rate_per_s = fs->weight_velocity_per_s;
    FollowLinearGoal(residual, r.rate_per_s, r.target - fs->weight_goal, clock.spring);
    r.smoothed = std::clamp(r.target + residual, 0.0f, 1.0f);
  }
  r.weight = w.contact_given ? w.contact * r.smoothed : r.smoothed;
  if (!w.contact_given && AnimatedFootUnderGround(w, pelvis_y_m) && w.ground_factor > 0.0f) {
    // With derived contact, a foot that the animation, moved with the pelvis, puts into the
    // ground is lifted out at once, planted or swinging: its weight never lags (as its position
    // never lags under the goal). A given curve is the engine's word and is kept.
    r.weight = 1.0f;
    r.smoothed = 1.0f;
    r.rate_per_s = 0.0f;
  }
  return r;
}

void StoreFootState(const FrameClock& clock, const FootInput& foot, const FootWork& w,
                    const FootAnswer& answer, const FootWeight& weight, FootState* fs) {
  fs->initialized = true;
  fs->smoothed_position = answer.reference;
  fs->smoothed_velocity_mps = answer.position_rate_mps;
  fs->smoothed_rotation = answer.ground_rotation;
  fs->smoothed_angular_velocity_rps = answer.rotation_rate_rps;
  fs->goal_position = w.goal_reference;
  fs->goal_rotation = w.goal_ground_rotation;
  // Settled once on the goal, or lifted.
  fs->settling = fs->settling && w.contact >= kPlantedContact &&
                 answer.reference.y > w.goal_reference.y + kSettledGap_m;
  fs->smoothed_weight = weight.smoothed;
  fs->weight_velocity_per_s = weight.rate_per_s;
  fs->weight_goal = weight.target;
  fs->previous_ankle = foot.ankle_position;
  fs->previous_reference = w.reference;
  fs->previous_rotation = foot.ankle_rotation;
  fs->before_sole = fs->previous_sole;
  fs->before_dt_s = w.history ? clock.dt_s : 0.0f;
  fs->previous_sole = w.sole_points;
}

bool AimPlantRay(const SolverSettings& settings, const CharacterPlan& plan, const FootOutput& o,
                 const GroundProbe& probe, FootWork* w, GroundRay* ray, float* max_y) {
  if (!settings.plant_prediction || w->locked || w->contact >= kSwingContact) return false;
  float height;
  if (o.grounded) {
    height = w->sole_height_m;
  } else if (probe.grounded) {
    height = w->animated_sole_y - probe.ground_height_m;
  } else {
    return false;  // nothing to measure the fall against
  }
  const float descent = w->vertical_speed_mps < -kMinDescentSpeed_mps ? -w->vertical_speed_mps
                                                                      : kDefaultDescentSpeed_mps;
  w->plant_time_s = std::clamp(height / descent, 0.0f, kMaxPlantTime_s);
  const glm::vec3 at = w->reference + plan.velocity_h * w->plant_time_s;
  *ray = DownRay(at, w->reference.y + settings.ray_start_above_m, plan.foot_ray_length_m,
                 settings.ik_layer_mask);
  *max_y = w->animated_sole_y + settings.step_max_height_m;
  return true;
}

void ReadPlantHit(const GroundQuery& ground, const FootWork& w, const GroundHit& hit,
                  FootOutput* o) {
  if (!hit.hit) return;
  o->plant_predicted = true;
  o->plant_point = hit.point;
  o->plant_normal = hit.normal;
  o->plant_time_s = w.plant_time_s;
  const PartMotion* part = hit.part_id != 0 ? ground.FindPart(hit.part_id) : nullptr;
  if (part == nullptr) return;
  // The part's rigid motion over the time to the landing, applied to the hit's tangent plane.
  const float t = w.plant_time_s;
  const float turn = glm::length(part->angular_velocity_rps) * t;  // radians
  const glm::quat spin = turn > 1e-6f
                             ? glm::angleAxis(turn, part->angular_velocity_rps * (t / turn))
                             : glm::quat(1.0f, 0, 0, 0);
  const glm::vec3 moved =
      part->position + part->velocity_mps * t + spin * (hit.point - part->position);
  const glm::vec3 normal = glm::normalize(spin * hit.normal);
  o->plant_normal = normal;
  if (normal.y >= kMinSupportNormalY) {
    o->plant_point.y = PlaneHeightAt(moved, normal, hit.point);
  } else {
    o->plant_point = moved;  // too steep to stand on: where that point of the part will be
  }
}

bool OutputIsFinite(const CharacterOutput& out) {
  // x * 0 is 0 for every finite x and NaN for an infinity or a NaN, so one sum of such products
  // is finite exactly when every value is: no branch per value.
  float zero = Zeroed(out.pelvis_offset);
  for (const FootOutput& o : out.feet) {
    zero += Zeroed(o.ik_position) + Zeroed(o.ik_rotation) + o.position_weight * 0.0f +
            o.rotation_weight * 0.0f + Zeroed(o.ground_point) + Zeroed(o.ground_normal) +
            o.contact_weight * 0.0f + Zeroed(o.plant_point) + Zeroed(o.plant_normal) +
            o.plant_time_s * 0.0f;
  }
  return zero == 0.0f;
}

void FallBackToAnimation(const FootInput& foot, FootOutput* o) {
  *o = FootOutput{};
  o->ik_position = foot.ankle_position;
  o->ik_rotation = foot.ankle_rotation;
  o->ground_point = foot.ankle_position;
}

}  // namespace footfall::core::stage

namespace footfall::core {
namespace {

// Ceiling rule: re-casts through a slab (under its top face, then under its far side) and two
// spare (a second slab, overlapping solids).
constexpr int kMaxCeilingPasses = 4;
// A re-cast starts this far under the rejected hit so that it does not hit the same face again.
constexpr float kRecastGap_m = 1e-3f;

constexpr size_t kStackRays = 64;
constexpr size_t kStackFeet = 8;

// Storage for `count` objects of an implicit-lifetime type: on the stack when count <= N, else in
// a per-thread buffer that only grows (large characters allocate once per thread, then never).
// `Tag` keeps call sites apart; SolveCharacter holds at most one Scratch per Tag at a time and is
// never re-entered on one thread (GroundQuery implementations do not call back into it).
template <typename T, size_t N, typename Tag>
class Scratch {
  static_assert(std::is_trivially_copyable_v<T> && std::is_trivially_destructible_v<T>);

 public:
  explicit Scratch(size_t count) : size_(count) {
    if (count <= N) {
      // A byte array begins the lifetime of implicit-lifetime objects in it (C++20, P0593).
      data_ = std::launder(reinterpret_cast<T*>(storage_));
    } else {
      thread_local std::vector<T> heap;
      if (heap.size() < count) heap.resize(count);
      data_ = heap.data();
    }
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;

  T& operator[](size_t i) { return data_[i]; }
  std::span<T> span(size_t offset, size_t count) { return {data_ + offset, count}; }
  size_t size() const { return size_; }

 private:
  alignas(T) std::byte storage_[N * sizeof(T)];
  T* data_ = nullptr;
  size_t size_ = 0;
};

struct RayTag {};
struct HitTag {};
struct CeilingTag {};
struct IndexTag {};
struct FootTag {};
struct TrackTag {};

// The ceiling rule's memory of one ray across its re-casts.
struct CeilingTrack {
  // Solids the ray is inside: entered through a rejected front face, not yet left through a back
  // face. Only consistent outward winding makes it a true count; see the fallback.
  uint32_t solids = 0;
  // The first back face skipped as a slab's far side: what a rule by height alone accepts. It is
  // taken when nothing is found below it (inverted or mixed winding: an open ceiling over a
  // floor wound upside down), so no ray loses ground to face orientation.
  bool has_fallback = false;
  GroundHit fallback;
};

// Casts `rays`, then applies the ceiling rule: a hit above its ray's `max_y` is not ground; the
// ray is re-cast from just under it (the rays are advanced in place) until it finds ground low
// enough, leaves its range, or kMaxCeilingPasses re-casts are spent. A re-cast that starts inside
// the rejected slab (its top was a front face) sees the slab's far side first, a back face: it is
// skipped too, and the ray goes on down to what lies under the slab. Only re-casts look at faces:
// a ray's first hit is ground or ceiling by height alone, whatever its face. `gather_*` hold at
// least rays.size() entries. A re-cast hit's distance_m counts from the re-cast origin.
//
//   o        ray origin, above the shelf
//   |
//   X#####   top: a front face above max_y, a ceiling; the re-cast starts inside the slab
//   ##X###   underside, met from inside: a back face below max_y, the slab's far side, skipped
//   |
//   a        foot
//   X=====   floor: ground
void CastWithCeilingRule(const GroundQuery& ground, std::span<GroundRay> rays,
                         std::span<GroundHit> hits, std::span<const float> max_y,
                         std::span<GroundRay> gather_rays, std::span<GroundHit> gather_hits,
                         std::span<uint32_t> gather_index) {
  ground.CastRays(rays, hits);
  // Only rays whose first hit is a ceiling are tracked: gather_index[0, active).
  Scratch<CeilingTrack, kStackRays, TrackTag> track(rays.size());
  size_t active = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    if (!hits[i].hit || hits[i].point.y <= max_y[i]) continue;  // ground, or a miss
    track[i] = CeilingTrack{};
    gather_index[active++] = static_cast<uint32_t>(i);
  }
  for (int pass = 0; active > 0; ++pass) {
    size_t count = 0;  // re-cast rays, compacted into gather_index[0, count) (count <= j)
    for (size_t j = 0; j < active; ++j) {
      const uint32_t i = gather_index[j];
      GroundHit& hit = hits[i];
      CeilingTrack& track_i = track[i];
      if (!hit.hit) {
        if (track_i.has_fallback) hit = track_i.fallback;
        continue;
      }
      if (hit.point.y > max_y[i]) {  // a ceiling: a face of a slab above the foot
        if (hit.front_face) {
          ++track_i.solids;
        } else if (track_i.solids > 0) {
          --track_i.solids;
        }
      } else if (!hit.front_face && track_i.solids > 0) {  // the far side of a rejected slab
        --track_i.solids;
        if (!track_i.has_fallback) {
          track_i.has_fallback = true;
          track_i.fallback = hit;
        }
      } else {
        continue;  // ground
      }
      hit.hit = false;
      const float used = hit.distance_m + kRecastGap_m;
      const float remaining = rays[i].max_distance_m - used;
      if (pass == kMaxCeilingPasses || !(remaining > 0.0f)) {
        if (track_i.has_fallback) hit = track_i.fallback;
        continue;
      }
      rays[i].origin += rays[i].direction * used;
      rays[i].max_distance_m = remaining;
      gather_rays[count] = rays[i];
      gather_index[count] = i;
      ++count;
    }
    if (count == 0) return;
    ground.CastRays(gather_rays.first(count), gather_hits.first(count));
    for (size_t j = 0; j < count; ++j) hits[gather_index[j]] = gather_hits[j];
    active = count;
  }
}

}  // namespace

// The stages (solver_stages.h) in order over the character's working set: the rays' plan, the
// feet (FootWork), the rays and hits in one batch.
// Flattened: the stages inline into it, so that naming them costs nothing.
[[gnu::flatten]] void SolveCharacter(const GroundQuery& ground, const SolverSettings& settings,
                                     const CharacterInput& input, CharacterState* state,
                                     CharacterOutput* out) {
  const size_t foot_count = input.feet.size();
  out->feet.resize(foot_count);
  out->pelvis_offset = glm::vec3(0.0f);
  const stage::FrameClock clock = stage::BeginFrame(settings, input, state);
  const stage::CharacterPlan plan = stage::PlanCharacter(settings, input);

  Scratch<GroundRay, kStackRays * 2, RayTag> rays(plan.capacity);
  Scratch<GroundHit, kStackRays * 2, HitTag> hits(plan.capacity);
  Scratch<float, kStackRays, CeilingTag> max_y(plan.ray_count + foot_count);
  Scratch<uint32_t, kStackRays, IndexTag> gather_index(plan.ray_count);
  Scratch<stage::FootWork, kStackFeet, FootTag> work(foot_count);
  const std::span<float> main_max_y(&max_y[0], plan.ray_count);
  auto foot_state = [state](size_t i) { return state != nullptr ? &state->feet[i] : nullptr; };

  // Probe: every ray of the character in one batch, then the capsule's ground facts.
  for (size_t i = 0; i < foot_count; ++i) {
    stage::AimFootRays(settings, plan, input.feet[i], &work[i],
                       rays.span(i * plan.probes, plan.probes),
                       main_max_y.subspan(i * plan.probes, plan.probes));
  }
  stage::AimBodyRays(settings, plan, input, rays.span(0, plan.ray_count), main_max_y);
  CastWithCeilingRule(ground, rays.span(0, plan.ray_count), hits.span(0, plan.ray_count),
                      main_max_y, rays.span(plan.gather_base, plan.ray_count),
                      hits.span(plan.gather_base, plan.ray_count),
                      gather_index.span(0, plan.ray_count));
  const std::span<const GroundHit> body = hits.span(plan.body_base, plan.body_rays);
  stage::SolveGroundProbe(
      settings, input, body,
      plan.ik_view ? hits.span(plan.ik_view_base, plan.body_rays) : std::span<GroundHit>(),
      plan.look_ahead ? &hits[plan.ahead_index] : nullptr, &out->ground);
  const float floor_y = stage::AnimationFloor(input, out->ground, body);

  // Each foot's footprint, contact, lock and goal.
  for (size_t i = 0; i < foot_count; ++i) {
    const FootInput& foot = input.feet[i];
    stage::FootWork& w = work[i];
    FootOutput& o = out->feet[i];
    o = FootOutput{};
    stage::FitFootprint(settings, plan, foot, hits.span(i * plan.probes, plan.probes), &w, &o);
    stage::ReadGroundMotion(ground, &w, &o);
    stage::RideGround(ground, foot_state(i), &w);
    stage::ReadFootHistory(clock, input, foot, foot_state(i), &w);
    stage::FootContact(settings, clock, input, foot, floor_y, foot_state(i), &w);
    o.contact_weight = w.contact;
    if (state != nullptr) stage::PlantWhereSeen(clock, w, state->pelvis_offset, foot_state(i));
    stage::LockFoot(settings, clock, foot_state(i), &w);
    stage::FootGoal(settings, foot, &w);
  }

  // The pelvis, for the lowest planted foot.
  const float pelvis_target = stage::PelvisTarget(settings, work.span(0, foot_count), input.feet);
  out->pelvis_offset =
      glm::vec3(0.0f, stage::SmoothPelvis(settings, clock, pelvis_target, state), 0.0f);
  const glm::vec3 hip = input.root_position + kUp * settings.leg_length_m + out->pelvis_offset;

  // Each foot's answer: smoothing, reach, weight; plant rays for swinging feet.
  size_t plant_count = 0;
  for (size_t i = 0; i < foot_count; ++i) {
    const FootInput& foot = input.feet[i];
    stage::FootWork& w = work[i];
    FootOutput& o = out->feet[i];
    FootState* fs = foot_state(i);
    stage::FootAnswer answer = stage::SmoothFoot(settings, clock, foot, fs, &w);
    const float ground_factor =
        stage::LimitReach(settings, foot, w, out->pelvis_offset, hip, &answer);
    const stage::FootWeight weight =
        stage::WeighFoot(clock, w, fs, answer.smoothed, ground_factor, out->pelvis_offset.y);
    o.ik_position = answer.position;
    o.ik_rotation = answer.rotation;
    o.position_weight = weight.weight;
    o.rotation_weight = weight.weight;
    o.locked = w.locked;
    if (fs != nullptr) {
      stage::StoreFootState(clock, foot, w, answer, weight, fs);
      stage::StoreRide(w, fs);
    }
    if (stage::AimPlantRay(settings, plan, o, out->ground, &w, &rays[plan.plant_base + plant_count],
                           &max_y[plan.ray_count + plant_count])) {
      w.plant_ray = static_cast<int>(plant_count++);
    }
  }

  // Plant prediction needs the feet's heights, so its rays are a second batch.
  if (plant_count > 0) {
    CastWithCeilingRule(
        ground, rays.span(plan.plant_base, plant_count), hits.span(plan.plant_base, plant_count),
        std::span<const float>(&max_y[plan.ray_count], plant_count),
        rays.span(plan.gather_base, plant_count), hits.span(plan.gather_base, plant_count),
        gather_index.span(0, plant_count));
    for (size_t i = 0; i < foot_count; ++i) {
      if (work[i].plant_ray < 0) continue;
      stage::ReadPlantHit(ground, work[i],
                          hits[plan.plant_base + static_cast<size_t>(work[i].plant_ray)],
                          &out->feet[i]);
    }
  }

  if (!stage::OutputIsFinite(*out)) {
    // Never answer NaN or Inf: the animated pose, unweighted, and a fresh start next frame.
    for (size_t i = 0; i < foot_count; ++i)
      stage::FallBackToAnimation(input.feet[i], &out->feet[i]);
    out->pelvis_offset = glm::vec3(0.0f);
    if (state != nullptr) {
      ResetCharacterState(foot_count, state);
      return;
    }
  }
  if (state != nullptr) {
    state->initialized = true;
    state->last_time_s = input.time_s;
    state->last_root_position = input.root_position;
  }
}

}  // namespace footfall::core

#include "server/core/solver.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <glm/geometric.hpp>
#include <limits>
#include <new>
#include <type_traits>

#include "server/core/contact.h"
#include "server/core/continuity.h"
#include "server/core/conventions.h"
#include "server/core/foot_lock.h"
#include "server/core/foot_rotation.h"
#include "server/core/footprint.h"
#include "server/core/smoothing.h"

namespace footfall::core {
namespace {

constexpr float kPi = 3.14159265358979323846f;
constexpr float kRadPerDeg = kPi / 180.0f;
constexpr glm::vec3 kDown{0.0f, -1.0f, 0.0f};
constexpr float kNoCeiling = std::numeric_limits<float>::infinity();

// Ceiling rule: re-casts through a slab (under its top face, then under its far side) and two
// spare (a second slab, overlapping solids).
constexpr int kMaxCeilingPasses = 4;
// A re-cast starts this far under the rejected hit so that it does not hit the same face again.
constexpr float kRecastGap_m = 1e-3f;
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

// An animated sole point this far under the ground is in it (weight 1 at once), meters.
constexpr float kPenetrationSlack_m = 0.005f;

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

// Everything the solver works out for one foot between the phases of a frame.
struct FootWork {
  bool toes = false;                   // toes algorithm in use for this foot
  glm::vec3 reference{0.0f};           // the joint the rays are cast under, world, meters
  float joint_height_m = 0.0f;         // that joint's height above the sole
  float animated_sole_y = 0.0f;        // world Y of the animated sole under the reference
  glm::vec3 flat_forward{0, 0, 1.0f};  // the seed's zFlat
  glm::vec3 flat_lateral{1.0f, 0, 0};  // the foot's local +X, flattened
  bool history = false;                // a previous frame of this foot exists (dt > 0)
  float vertical_speed_mps = 0.0f;     // animated ankle, with history
  float sole_height_m = 0.0f;          // animated sole above the support plane
  bool contact_given = false;
  float contact = 0.0f;
  // Goal after locking (unsmoothed): the reference joint's target and the ground rotation, the
  // animation's heel lift, the foot rotation with it composed on top, and the ankle target.
  glm::vec3 goal_reference{0.0f};
  glm::quat goal_ground_rotation{1.0f, 0, 0, 0};
  glm::quat heel_lift{1.0f, 0, 0, 0};
  glm::quat goal_rotation{1.0f, 0, 0, 0};
  glm::vec3 goal_position{0.0f};
  // The plane fitted under the foot this frame (grounded feet only).
  bool has_ground_plane = false;
  glm::vec3 ground_point{0.0f};
  glm::vec3 ground_normal{0.0f, 1.0f, 0.0f};
  float pin_fraction = 0.0f;   // 1 pinned .. 0 live
  float ground_factor = 0.0f;  // grounded, or held by a pin
  float base_weight = 0.0f;    // contact * ground_factor (before the reach taper)
  bool locked = false;
  bool lock_taken = false;      // this frame
  ContactPoints sole_points{};  // animated, world (derived contact)
  int plant_ray = -1;           // index in the plant batch
  float plant_time_s = 0.0f;
};

glm::vec3 Horizontal(const glm::vec3& v) { return {v.x, 0.0f, v.z}; }

// Hysteresis of derived contact on a stream (contact.h kMaxContactGap_s): a planted foot (contact
// >= 0.5) has contact 1, so it locks and is weighted at once; one whose contact dips below 0.5
// for less than kMaxContactGap_s stays planted.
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

// The ankle target for a reference-joint target, the ground rotation and the animation's heel
// lift (FootWork). A rigid sole whose heel the animation lifts rolls over the front end of its
// footprint (probe_ball_offset_m ahead of the ankle, on the sole): that point stays where the
// flat foot put it, on the ground, and the ankle rises about it. Without a lift, or with no
// ground under the foot (the animation's own rotation), the ankle of AnkleFromReference.
glm::vec3 AnkleTarget(const FootWork& w, const FootInput& foot, const SolverSettings& settings,
                      const glm::vec3& reference, const glm::quat& ground_rotation,
                      const glm::quat& rotation) {
  if (!w.has_ground_plane || w.heel_lift.w >= 1.0f) {
    return AnkleFromReference(w, foot, reference, rotation);
  }
  const glm::vec3 front_local(0.0f, -settings.foot_height_m, settings.probe_ball_offset_m);
  const glm::vec3 flat_ankle = AnkleFromReference(w, foot, reference, ground_rotation);
  const glm::vec3 front = flat_ankle + ground_rotation * front_local;
  return front - rotation * front_local;
}

GroundRay DownRay(const glm::vec3& at, float top_y, float length_m, uint32_t mask) {
  GroundRay ray;
  ray.origin = glm::vec3(at.x, top_y, at.z);
  ray.direction = kDown;
  ray.max_distance_m = length_m;
  ray.layer_mask = mask;
  return ray;
}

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

// The reach of a foot's leg from its hip to its ankle, meters (FootInput.leg_length_m).
float LegReach(const FootInput& foot, const SolverSettings& settings) {
  return foot.leg_length_m.value_or(settings.leg_length_m - settings.foot_height_m);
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

// Pelvis target (<= 0, meters along Y): lowered by what the lowest planted foot needs: its drop
// below the animated ankle (the leg keeps the bend the animation gave it), and for a foot whose
// hip is given at least what brings its target within the leg's reach (less kReachMargin_m).
float PelvisTarget(const SolverSettings& settings, std::span<const FootWork> work,
                   std::span<const FootInput> feet) {
  if (!settings.pelvis) return 0.0f;
  float need = 0.0f;
  for (size_t i = 0; i < work.size(); ++i) {
    float drop = feet[i].ankle_position.y - work[i].goal_position.y;
    if (feet[i].hip_position.has_value()) {
      drop = std::max(drop, DropToReach(*feet[i].hip_position, work[i].goal_position,
                                        LegReach(feet[i], settings) - kReachMargin_m));
    }
    need = std::max(need, work[i].base_weight * std::max(0.0f, drop));
  }
  return -std::min(need, settings.pelvis_max_offset_m);
}

// How far (s in [0, 1]) the way from `animated` (the animated ankle moved with the pelvis, within
// the leg's reach by construction) to `target` can go and stay within `reach` of `hip`: 1 when
// the target is reachable. The answer is then the target blended back toward the animation by
// 1 - s, position and rotation alike, so a target the leg cannot reach is never answered and the
// foot keeps a pose between the animation's and the corrected one.
float ReachableFraction(const glm::vec3& hip, const glm::vec3& animated, const glm::vec3& target,
                        float reach) {
  const glm::vec3 v = animated - hip;
  const glm::vec3 u = target - animated;
  const float r2 = reach * reach;
  if (glm::dot(target - hip, target - hip) <= r2) return 1.0f;
  const float vv = glm::dot(v, v);
  if (vv >= r2) return 0.0f;  // the animation itself is stretched to the limit
  // |v + s u| = reach, the root in (0, 1).
  const float uu = glm::dot(u, u), uv = glm::dot(u, v);
  const float s = (-uv + std::sqrt(std::max(0.0f, uv * uv - uu * (vv - r2)))) / uu;
  return std::clamp(s, 0.0f, 1.0f);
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

bool Finite(const glm::vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
bool Finite(const glm::quat& q) { return Finite(glm::vec3(q.x, q.y, q.z)) && std::isfinite(q.w); }

bool OutputIsFinite(const CharacterOutput& out) {
  if (!Finite(out.pelvis_offset)) return false;
  for (const FootOutput& o : out.feet) {
    if (!Finite(o.ik_position) || !Finite(o.ik_rotation) || !std::isfinite(o.position_weight) ||
        !std::isfinite(o.rotation_weight) || !Finite(o.ground_point) || !Finite(o.ground_normal) ||
        !std::isfinite(o.contact_weight) || !Finite(o.plant_point) || !Finite(o.plant_normal) ||
        !std::isfinite(o.plant_time_s)) {
      return false;
    }
  }
  return true;
}

void FallBackToAnimation(const FootInput& foot, FootOutput* o) {
  *o = FootOutput{};
  o->ik_position = foot.ankle_position;
  o->ik_rotation = foot.ankle_rotation;
  o->ground_point = foot.ankle_position;
}

}  // namespace

void SolveCharacter(const GroundQuery& ground, const SolverSettings& settings,
                    const CharacterInput& input, CharacterState* state, CharacterOutput* out) {
  const size_t foot_count = input.feet.size();
  out->feet.resize(foot_count);
  out->pelvis_offset = glm::vec3(0.0f);

  // Time and history (continuity.h). A changed foot count is a new character as far as state
  // goes; so is a frame that does not follow the last one.
  float dt = 0.0f;
  bool continuous = false;
  if (state != nullptr) {
    if (state->feet.size() != foot_count) ResetCharacterState(foot_count, state);
    const Continuity continuity = CheckContinuity(*state, input);
    if (continuity.reset) ResetCharacterState(foot_count, state);
    continuous = continuity.continuous;
    dt = continuity.dt_s;
  }
  const bool smoothing = state != nullptr && continuous && settings.smoothing_hz > 0.0f;
  const SpringStep spring = MakeSpringStep(SpringOmega(settings.smoothing_hz), dt);

  // Ray layout of this character: [feet x probes][body][body on ik layers][ahead].
  const FootprintLayout layout =
      MakeFootprintLayout(settings.probe_count, settings.probe_heel_offset_m,
                          settings.probe_ball_offset_m, settings.probe_side_offset_m);
  const size_t probes = layout.count;
  const size_t body_rays = probes == 1 ? 1 : 5;
  const bool ik_view = settings.ik_layer_mask != settings.body_layer_mask;
  const glm::vec3 velocity_h = Horizontal(input.root_velocity_mps);
  const float speed_h = glm::length(velocity_h);
  const bool look_ahead = speed_h >= kMinStepProbeSpeed_mps;
  const size_t body_base = foot_count * probes;
  const size_t ik_view_base = body_base + body_rays;
  const size_t ahead_index = ik_view_base + (ik_view ? body_rays : 0);
  const size_t ray_count = ahead_index + (look_ahead ? 1 : 0);
  // Main rays, then the plant rays (one per foot at most), then the gather area for re-casts.
  const size_t plant_base = ray_count;
  const size_t gather_base = plant_base + foot_count;
  const size_t capacity = gather_base + ray_count;

  Scratch<GroundRay, kStackRays * 2, RayTag> rays(capacity);
  Scratch<GroundHit, kStackRays * 2, HitTag> hits(capacity);
  Scratch<float, kStackRays, CeilingTag> max_y(ray_count + foot_count);
  Scratch<uint32_t, kStackRays, IndexTag> gather_index(ray_count);
  Scratch<FootWork, kStackFeet, FootTag> work(foot_count);

  const glm::vec3 root_forward = FlatForward(input.root_rotation, kFootForwardLocal);
  const glm::vec3 root_lateral = glm::cross(kUp, root_forward);
  const float cos_max_tilt = std::cos(settings.max_foot_angle_deg * kRadPerDeg);
  const float sin_max_tilt = std::sin(settings.max_foot_angle_deg * kRadPerDeg);
  const float foot_ray_length = settings.ray_start_above_m + settings.ray_length_below_m;

  // Phase 1: every ray of the character.
  for (size_t i = 0; i < foot_count; ++i) {
    const FootInput& foot = input.feet[i];
    FootWork& w = work[i];
    w = FootWork{};
    w.toes = settings.algorithm == Algorithm::kToes && foot.toe_position.has_value();
    w.reference = w.toes ? *foot.toe_position : foot.ankle_position;
    w.joint_height_m = w.toes ? settings.toe_height_m : settings.foot_height_m;
    w.animated_sole_y = w.reference.y - w.joint_height_m;
    w.flat_forward = FlatForward(foot.ankle_rotation, root_forward);
    w.flat_lateral = glm::cross(kUp, w.flat_forward);
    for (size_t k = 0; k < probes; ++k) {
      // The reference ray under the reference joint; the footprint around the ankle.
      const glm::vec2 offset = layout.offsets_m[k];
      const glm::vec3 at =
          k == 0 && layout.has_reference_ray
              ? w.reference
              : foot.ankle_position + w.flat_forward * offset.x + w.flat_lateral * offset.y;
      rays[i * probes + k] = DownRay(at, w.reference.y + settings.ray_start_above_m,
                                     foot_ray_length, settings.ik_layer_mask);
      max_y[i * probes + k] = w.animated_sole_y + settings.step_max_height_m;
    }
  }
  const float body_start =
      std::max(settings.ray_start_above_m, settings.step_max_height_m + kBodyStartMargin_m);
  const float body_top = input.root_position.y + body_start;
  const float body_length = body_start + settings.ray_length_below_m;
  const float body_ceiling = input.root_position.y + settings.step_max_height_m;
  const glm::vec3 body_offsets[5] = {glm::vec3(0.0f), root_forward, -root_forward, root_lateral,
                                     -root_lateral};
  for (size_t k = 0; k < body_rays; ++k) {
    const glm::vec3 at = input.root_position + body_offsets[k] * settings.capsule_radius_m;
    rays[body_base + k] = DownRay(at, body_top, body_length, settings.body_layer_mask);
    max_y[body_base + k] = body_ceiling;
    if (ik_view) {
      rays[ik_view_base + k] = DownRay(at, body_top, body_length, settings.ik_layer_mask);
      max_y[ik_view_base + k] = body_ceiling;
    }
  }
  if (look_ahead) {
    const float distance =
        std::max(settings.capsule_radius_m, speed_h * settings.step_look_ahead_s);
    const glm::vec3 at = input.root_position + velocity_h * (distance / speed_h);
    rays[ahead_index] = DownRay(at, body_top, body_length, settings.body_layer_mask);
    max_y[ahead_index] = kNoCeiling;  // a rise above step_max_height_m is a wall, reported
  }

  CastWithCeilingRule(ground, rays.span(0, ray_count), hits.span(0, ray_count),
                      std::span<const float>(&max_y[0], ray_count),
                      rays.span(gather_base, ray_count), hits.span(gather_base, ray_count),
                      gather_index.span(0, ray_count));

  // Phase 2: the capsule probe (plant prediction falls back on its ground).
  SolveGroundProbe(settings, input, hits.span(body_base, body_rays),
                   ik_view ? hits.span(ik_view_base, body_rays) : std::span<GroundHit>(),
                   look_ahead ? &hits[ahead_index] : nullptr, &out->ground);

  // The animation's floor: the root, unless it is airborne over the ground under its capsule.
  float floor_y = input.root_position.y;
  if (out->ground.grounded) {
    float body_top = -std::numeric_limits<float>::infinity();
    for (size_t k = 0; k < body_rays; ++k) {
      if (hits[body_base + k].hit) body_top = std::max(body_top, hits[body_base + k].point.y);
    }
    if (floor_y > body_top + kAirborneHeight_m) floor_y = body_top;
  }

  // Phase 3: each foot's live solution, contact and lock.
  for (size_t i = 0; i < foot_count; ++i) {
    const FootInput& foot = input.feet[i];
    FootWork& w = work[i];
    FootOutput& o = out->feet[i];
    o = FootOutput{};
    const std::span<const GroundHit> foot_hits = hits.span(i * probes, probes);
    const SupportPlane support = FitSupportPlane(foot_hits, w.reference, settings.step_min_height_m,
                                                 layout.has_reference_ray ? 0 : -1);
    const bool grounded =
        support.found && (layout.has_reference_ray ? foot_hits[0].hit : support.hit_count >= 2);
    o.grounded = grounded;
    // The animation's heel lift (toes algorithm only; the ankle algorithm pivots about the ankle,
    // where lifting the heel would sink the toes): the animated foot's toes-down pitch from the
    // horizontal, about the foot's local +X. It is added on top of the ground rotation, so that
    // at toe-off the foot rolls over the front of its sole as the animation does (AnkleTarget)
    // instead of being held flat (which pulls the ankle back and down, out of the leg's reach).
    glm::quat heel_lift(1.0f, 0, 0, 0);
    if (w.toes) {
      const float forward_y = (foot.ankle_rotation * kFootForwardLocal).y;
      if (-forward_y > kMinHeelLiftSin) {  // a flat foot skips the lift's work
        heel_lift = glm::angleAxis(std::asin(std::min(-forward_y, 1.0f)), kFootLateralLocal);
      }
    }
    // Live (unlocked) solution, for the reference joint: its target and the ground rotation.
    glm::vec3 live_reference;
    glm::quat live_ground_rotation;
    if (grounded) {
      const glm::vec3 up = ClampTilt(support.normal, cos_max_tilt, sin_max_tilt);
      live_ground_rotation = GroundAlignedRotation(up, w.flat_forward);
      live_reference = support.point + up * w.joint_height_m;
      w.has_ground_plane = true;
      w.ground_point = support.point;
      w.ground_normal = support.normal;
      w.sole_height_m = w.animated_sole_y - support.point.y;
      o.ground_point = support.point;
      o.ground_normal = support.normal;
      o.ground_layer = support.layer;
    } else {
      live_reference = w.reference;
      live_ground_rotation = foot.ankle_rotation * glm::conjugate(heel_lift);  // + lift = animated
      w.sole_height_m = std::numeric_limits<float>::infinity();
      o.ground_point = w.reference - kUp * w.joint_height_m;
      o.ground_normal = kUp;
    }

    FootState* fs = state != nullptr ? &state->feet[i] : nullptr;
    w.history = continuous && fs != nullptr && fs->initialized;
    // The reference joint's speed over the last frame (the lock's stillness test), less the
    // root's vertical velocity (a planted foot carried up a slope by the character controller
    // rises with the root); unknown without history.
    float reference_speed = -1.0f;
    if (w.history) {
      const glm::vec3 velocity = (w.reference - fs->previous_reference) / dt;
      reference_speed = glm::length(velocity - glm::vec3(0.0f, input.root_velocity_mps.y, 0.0f));
      w.vertical_speed_mps = (foot.ankle_position.y - fs->previous_ankle.y) / dt;
    }
    w.sole_points = AnimatedSolePoints(foot, settings);
    if (foot.contact_weight.has_value()) {
      w.contact_given = true;
      w.contact = std::clamp(*foot.contact_weight, 0.0f, 1.0f);
    } else if (grounded) {
      // Against the animation's own floor (the root), never the level's ground: a foot the
      // animation plants is in contact over a dip, a lower tread or a falling slope alike.
      const bool two_back = w.history && fs->before_dt_s > 0.0f;
      w.contact = DerivedFootContact(w.sole_points, w.history ? &fs->previous_sole : nullptr, dt,
                                     two_back ? &fs->before_sole : nullptr,
                                     two_back ? fs->before_dt_s : 0.0f,
                                     std::abs(input.root_velocity_mps.y), floor_y, settings);
      if (fs != nullptr) HoldDerivedContact(w.history ? dt : 0.0f, fs, &w.contact);
    } else {
      w.contact = 0.0f;
    }
    o.contact_weight = w.contact;

    glm::vec3 goal_reference = live_reference;
    glm::quat goal_ground_rotation = live_ground_rotation;
    if (fs != nullptr) {
      FootLockInput lock_input;
      lock_input.grounded = grounded;
      lock_input.contact = w.contact;
      lock_input.animated_reference = w.reference;
      lock_input.reference_speed_mps = reference_speed;
      lock_input.live_position = live_reference;
      lock_input.live_rotation = live_ground_rotation;
      lock_input.dt_s = w.history ? dt : 0.0f;
      const FootLockResult lock = StepFootLock(settings, lock_input, fs);
      goal_reference = lock.goal_position;
      goal_ground_rotation = lock.goal_rotation;
      w.pin_fraction = lock.pin_fraction;
      w.locked = lock.locked;
      w.lock_taken = lock.taken;
    }
    w.heel_lift = heel_lift;
    w.goal_reference = goal_reference;
    w.goal_ground_rotation = goal_ground_rotation;
    w.goal_rotation = glm::normalize(goal_ground_rotation * heel_lift);
    w.goal_position =
        AnkleTarget(w, foot, settings, goal_reference, goal_ground_rotation, w.goal_rotation);
    w.ground_factor = w.pin_fraction + (1.0f - w.pin_fraction) * (grounded ? 1.0f : 0.0f);
    w.base_weight = w.contact * w.ground_factor;
  }

  // Phase 4: the pelvis.
  const float pelvis_target = PelvisTarget(settings, work.span(0, foot_count), input.feet);
  float pelvis_y = pelvis_target;
  if (state != nullptr) {
    float velocity = 0.0f;
    if (continuous) {
      const float previous = state->pelvis_offset.y;
      if (settings.smoothing_hz > 0.0f) {
        float residual = previous - state->pelvis_goal_m;
        velocity = state->pelvis_velocity_mps.y;
        FollowLinearGoal(residual, velocity, pelvis_target - state->pelvis_goal_m, spring);
        pelvis_y = pelvis_target + residual;
      }
      const float max_step = settings.pelvis_max_speed_mps * dt;
      if (std::abs(pelvis_y - previous) > max_step) {
        pelvis_y = previous + std::copysign(max_step, pelvis_y - previous);
        velocity = (pelvis_y - previous) / dt;
      }
      pelvis_y = std::clamp(pelvis_y, -settings.pelvis_max_offset_m, 0.0f);
    }
    state->pelvis_offset = glm::vec3(0.0f, pelvis_y, 0.0f);
    state->pelvis_velocity_mps = glm::vec3(0.0f, velocity, 0.0f);
    state->pelvis_goal_m = pelvis_target;
  }
  out->pelvis_offset = glm::vec3(0.0f, pelvis_y, 0.0f);
  const glm::vec3 hip = input.root_position + kUp * settings.leg_length_m + out->pelvis_offset;

  // Phase 5: smoothing, reach taper, weights; plant rays for swinging feet.
  size_t plant_count = 0;
  for (size_t i = 0; i < foot_count; ++i) {
    const FootInput& foot = input.feet[i];
    FootWork& w = work[i];
    FootOutput& o = out->feet[i];
    FootState* fs = state != nullptr ? &state->feet[i] : nullptr;

    // Smoothing works on the reference joint's target and the ground rotation (what jumps when
    // the ground or a pin changes); the animation's heel lift is composed on afterwards, so that
    // a toe-off is never lagged or rate-limited.
    glm::vec3 reference = w.goal_reference;
    glm::quat ground_rotation = w.goal_ground_rotation;
    glm::vec3 position_rate(0.0f), rotation_rate(0.0f);
    const bool smooth_foot = smoothing && w.history;
    if (smooth_foot) {
      // The animation's own motion (horizontal travel and turning; none while pinned) carries
      // the output and the previous goal alike. What remains of the goal's change is a jump the
      // animation did not make (new ground, a lock, a release): the follower chases it.
      const float carry = 1.0f - w.pin_fraction;
      const glm::vec3 carried = carry * Horizontal(w.reference - fs->previous_reference);
      const glm::vec3 goal_step = w.goal_reference - (fs->goal_position + carried);
      const glm::vec3 residual_before = fs->smoothed_position - fs->goal_position;
      glm::vec3 residual = residual_before;
      position_rate = fs->smoothed_velocity_mps;
      FollowLinearGoal(residual, position_rate, goal_step, spring);
      if (w.contact >= kPlantedContact) {
        // Rate limit while planted: the output moves (beyond the carried animation) at most
        // planted_max_speed_mps toward its goal.
        const glm::vec3 move = residual - residual_before + goal_step;
        const float max_step = settings.planted_max_speed_mps * dt;
        const float move_length = glm::length(move);
        if (move_length > max_step) {
          const glm::vec3 limited = move * (max_step / move_length);
          residual = residual_before - goal_step + limited;
          position_rate = limited / dt;
        }
      }
      // Never under the goal: the goal stands on the ground (or is the animation), so a lagging
      // output below it is a foot in the ground. Rising out of it is never smoothed or limited.
      if (residual.y < 0.0f) {
        residual.y = 0.0f;
        position_rate.y = std::max(position_rate.y, 0.0f);
      }
      reference = w.goal_reference + residual;
      // Turn of the animated heading about +Y since the last frame, radians.
      const glm::vec3 previous_forward = FlatForward(fs->previous_rotation, w.flat_forward);
      const float turn = std::atan2(glm::cross(previous_forward, w.flat_forward).y,
                                    glm::dot(previous_forward, w.flat_forward));
      const glm::quat carry_turn =
          turn != 0.0f ? glm::angleAxis(carry * turn, kUp) : glm::quat(1.0f, 0, 0, 0);
      const glm::quat goal_carried = carry_turn * fs->goal_rotation;
      glm::vec3 rotation_residual =
          RotationVector(carry_turn * fs->smoothed_rotation * glm::inverse(goal_carried));
      const glm::vec3 rotation_step =
          RotationVector(w.goal_ground_rotation * glm::inverse(goal_carried));
      rotation_rate = fs->smoothed_angular_velocity_rps;
      FollowLinearGoal(rotation_residual, rotation_rate, rotation_step, spring);
      ground_rotation =
          glm::normalize(QuatFromRotationVector(rotation_residual) * w.goal_ground_rotation);
      if (w.lock_taken) {
        // A foot that plants stops where it is: the pin moves to the smoothed output
        // (horizontally, at the ground's height there, and its heading), so a residual left
        // from the swing does not slide or turn the planted foot to the goal. The height still
        // settles onto the ground.
        glm::vec3 pin(reference.x, w.goal_reference.y, reference.z);
        if (w.has_ground_plane) {  // the ground's height there, from the plane under the foot
          pin.y += PlaneHeightAt(w.ground_point, w.ground_normal, pin) -
                   PlaneHeightAt(w.ground_point, w.ground_normal, w.goal_reference);
        }
        fs->lock_position = w.goal_reference = pin;
        reference.y = std::max(reference.y, pin.y);  // reference.xz is the pin's already
        position_rate.x = position_rate.z = 0.0f;
        // The pin keeps the smoothed heading and the ground's tilt (a lagging tilt on curved
        // ground would sink the heel or the toes for the whole stance).
        fs->lock_rotation = w.goal_ground_rotation = GroundAlignedRotation(
            w.goal_ground_rotation * kUp, FlatForward(ground_rotation, w.flat_forward));
        ground_rotation = w.goal_ground_rotation;
        rotation_rate = glm::vec3(0.0f);
      }
    }
    // Unsmoothed, the output is the goal of phase 3.
    glm::quat rotation =
        smooth_foot ? glm::normalize(ground_rotation * w.heel_lift) : w.goal_rotation;
    glm::vec3 position = smooth_foot
                             ? AnkleTarget(w, foot, settings, reference, ground_rotation, rotation)
                             : w.goal_position;

    float ground_factor = w.ground_factor;
    if (foot.hip_position.has_value() && settings.pelvis) {
      // The leg's reach is known and the pelvis brings the hip down to the feet: the target
      // never lies beyond the reach (the animated ankle, moved with the pelvis, lies within it
      // too, so any blend of the two does). Without the pelvis a pinned foot would slide to
      // stay in reach; the taper below lets the IK stop it a little short instead.
      const glm::vec3 animated = foot.ankle_position + out->pelvis_offset;
      const float s = ReachableFraction(*foot.hip_position + out->pelvis_offset, animated, position,
                                        LegReach(foot, settings));
      if (s < 1.0f) {
        position = glm::mix(animated, position, s);
        rotation = glm::normalize(glm::slerp(foot.ankle_rotation, rotation, s));
      }
    } else {
      const glm::vec3 blended = glm::mix(foot.ankle_position, position, w.base_weight);
      ground_factor *= ReachWeight(hip, blended, foot.ankle_position, settings);
    }
    const float weight_target = w.contact_given ? ground_factor : w.contact * ground_factor;
    float smoothed_weight = weight_target;
    float weight_rate = 0.0f;
    if (smooth_foot) {
      float residual = fs->smoothed_weight - fs->weight_goal;
      weight_rate = fs->weight_velocity_per_s;
      FollowLinearGoal(residual, weight_rate, weight_target - fs->weight_goal, spring);
      smoothed_weight = std::clamp(weight_target + residual, 0.0f, 1.0f);
    }
    float weight = w.contact_given ? w.contact * smoothed_weight : smoothed_weight;
    if (!w.contact_given && AnimatedFootUnderGround(w, out->pelvis_offset.y) &&
        w.ground_factor > 0.0f) {
      // With derived contact, a foot that the animation, moved with the pelvis, puts into the
      // ground is lifted out at once, planted or swinging: its weight never lags (as its position
      // never lags under the goal). A given curve is the engine's word and is kept.
      weight = 1.0f;
      smoothed_weight = 1.0f;
      weight_rate = 0.0f;
    }

    o.ik_position = position;
    o.ik_rotation = rotation;
    o.position_weight = weight;
    o.rotation_weight = weight;
    o.locked = w.locked;

    if (fs != nullptr) {
      fs->initialized = true;
      fs->smoothed_position = reference;
      fs->smoothed_velocity_mps = position_rate;
      fs->smoothed_rotation = ground_rotation;
      fs->smoothed_angular_velocity_rps = rotation_rate;
      fs->goal_position = w.goal_reference;
      fs->goal_rotation = w.goal_ground_rotation;
      fs->smoothed_weight = smoothed_weight;
      fs->weight_velocity_per_s = weight_rate;
      fs->weight_goal = weight_target;
      fs->previous_ankle = foot.ankle_position;
      fs->previous_reference = w.reference;
      fs->previous_rotation = foot.ankle_rotation;
      fs->before_sole = fs->previous_sole;
      fs->before_dt_s = w.history ? dt : 0.0f;
      fs->previous_sole = w.sole_points;
    }

    if (settings.plant_prediction && !w.locked && w.contact < kSwingContact) {
      float height;
      if (o.grounded) {
        height = w.sole_height_m;
      } else if (out->ground.grounded) {
        height = w.animated_sole_y - out->ground.ground_height_m;
      } else {
        continue;  // nothing to measure the fall against
      }
      const float descent = w.vertical_speed_mps < -kMinDescentSpeed_mps ? -w.vertical_speed_mps
                                                                         : kDefaultDescentSpeed_mps;
      w.plant_time_s = std::clamp(height / descent, 0.0f, kMaxPlantTime_s);
      const glm::vec3 at = w.reference + velocity_h * w.plant_time_s;
      w.plant_ray = static_cast<int>(plant_count);
      rays[plant_base + plant_count] = DownRay(at, w.reference.y + settings.ray_start_above_m,
                                               foot_ray_length, settings.ik_layer_mask);
      max_y[ray_count + plant_count] = w.animated_sole_y + settings.step_max_height_m;
      ++plant_count;
    }
  }

  // Phase 6: plant prediction needs the feet's heights, so its rays are a second batch.
  if (plant_count > 0) {
    CastWithCeilingRule(
        ground, rays.span(plant_base, plant_count), hits.span(plant_base, plant_count),
        std::span<const float>(&max_y[ray_count], plant_count), rays.span(gather_base, plant_count),
        hits.span(gather_base, plant_count), gather_index.span(0, plant_count));
    for (size_t i = 0; i < foot_count; ++i) {
      const FootWork& w = work[i];
      if (w.plant_ray < 0) continue;
      const GroundHit& hit = hits[plant_base + static_cast<size_t>(w.plant_ray)];
      if (!hit.hit) continue;
      FootOutput& o = out->feet[i];
      o.plant_predicted = true;
      o.plant_point = hit.point;
      o.plant_normal = hit.normal;
      o.plant_time_s = w.plant_time_s;
    }
  }

  if (!OutputIsFinite(*out)) {
    // Never answer NaN or Inf: the animated pose, unweighted, and a fresh start next frame.
    for (size_t i = 0; i < foot_count; ++i) FallBackToAnimation(input.feet[i], &out->feet[i]);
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

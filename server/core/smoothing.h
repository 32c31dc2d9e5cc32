// Critically damped smoothing, exact in closed form, so a frame rate never changes the result.
#pragma once

#include <cmath>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

namespace footfall::core {

inline constexpr float kTwoPi = 6.28318530717958647692f;

// Angular frequency (rad/s) of the spring for a setting in hertz: omega = 2 pi f. At 20 Hz the
// spring settles a step to 2% in about 46 ms and never overshoots.
inline float SpringOmega(float smoothing_hz) { return kTwoPi * smoothing_hz; }

// One frame of a spring: omega, dt and the decay e^(-omega dt), computed once per frame and
// shared by every follower of a character (positions, rotations, weights, pelvis).
struct SpringStep {
  float omega_rps = 0.0f;
  float dt_s = 0.0f;
  float decay = 1.0f;  // e^(-omega dt)
};

inline SpringStep MakeSpringStep(float omega_rps, float dt_s) {
  return {omega_rps, dt_s, dt_s > 0.0f ? std::exp(-omega_rps * dt_s) : 1.0f};
}

// Advances the spring  x'' = -omega^2 x - 2 omega x'  (critically damped, pulling x to zero) by
// `dt_s` seconds with its exact solution
//   x(t) = (x0 + (v0 + omega x0) t) e^(-omega t)
//   v(t) = (v0 - omega (v0 + omega x0) t) e^(-omega t)
// `x` is any offset (meters, radians, weight), `velocity` its rate per second. Because this is
// the solution and not an integration step, N steps of dt equal one step of N dt exactly: a
// target that only changes at frame times gives the same trajectory at 30, 60 or 144 Hz.
// dt_s <= 0 leaves both unchanged.
template <typename T>
inline void CriticallyDampedDecay(T& x, T& velocity, const SpringStep& step) {
  if (!(step.dt_s > 0.0f)) return;
  const T j = velocity + step.omega_rps * x;
  x = (x + j * step.dt_s) * step.decay;
  velocity = (velocity - j * (step.omega_rps * step.dt_s)) * step.decay;
}

template <typename T>
inline void CriticallyDampedDecay(T& x, T& velocity, float omega_rps, float dt_s) {
  CriticallyDampedDecay(x, velocity, MakeSpringStep(omega_rps, dt_s));
}

// One frame of a critically damped follower whose goal moved linearly by `goal_step` during the
// frame (a first-order hold between the goals seen at consecutive frames: the best guess of a
// goal sampled once a frame, whose error shrinks with the square of the frame time).
//   residual: follower - goal. In: against the previous frame's goal; out: against the new one.
//   rate:     the follower's own velocity per second (apart from any motion carried outside).
// Exact: within the frame the goal moves at u = goal_step / dt, the residual settles toward the
// constant lag -2u/omega, and the offset from that lag is a free critically damped spring.
template <typename T>
inline void FollowLinearGoal(T& residual, T& rate, const T& goal_step, const SpringStep& step) {
  if (!(step.dt_s > 0.0f)) {
    residual = residual - goal_step;
    return;
  }
  if (step.omega_rps * step.dt_s < 1e-3f) {
    // The spring barely moves within the frame: the hold does not matter, and the lag term
    // 2u/omega would cancel catastrophically in floats.
    residual = residual - goal_step;
    CriticallyDampedDecay(residual, rate, step);
    return;
  }
  const T u = goal_step * (1.0f / step.dt_s);
  const T lag = u * (2.0f / step.omega_rps);
  T offset = residual + lag;
  T offset_rate = rate - u;
  CriticallyDampedDecay(offset, offset_rate, step);
  residual = offset - lag;
  rate = offset_rate + u;
}

template <typename T>
inline void FollowLinearGoal(T& residual, T& rate, const T& goal_step, float omega_rps,
                             float dt_s) {
  FollowLinearGoal(residual, rate, goal_step, MakeSpringStep(omega_rps, dt_s));
}

// Rotation vector (axis * angle, radians, angle in [0, pi]) of a unit quaternion, and back.
inline glm::vec3 RotationVector(glm::quat q) {
  if (q.w < 0.0f) q = -q;  // shortest arc
  const glm::vec3 v(q.x, q.y, q.z);
  const float s = glm::length(v);
  if (s < 1e-7f) return 2.0f * v;
  return v * (2.0f * std::atan2(s, q.w) / s);
}

inline glm::quat QuatFromRotationVector(const glm::vec3& r) {
  const float angle = glm::length(r);
  if (angle < 1e-7f) return glm::normalize(glm::quat(1.0f, 0.5f * r.x, 0.5f * r.y, 0.5f * r.z));
  return glm::angleAxis(angle, r / angle);
}

// Limits the change `to - from` to `max_step` (length); returns the limited end point.
inline glm::vec3 LimitStep(const glm::vec3& from, const glm::vec3& to, float max_step) {
  const glm::vec3 d = to - from;
  const float length = glm::length(d);
  if (length <= max_step || length <= 0.0f) return to;
  return from + d * (max_step / length);
}

}  // namespace footfall::core

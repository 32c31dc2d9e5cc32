#include "footfall/engine_frame.h"

#include <cmath>

namespace footfall {
namespace {

// One mapping as a signed axis permutation: canonical axis i = sign[i] * engine axis axis[i],
// times meters_per_unit for lengths. M is orthogonal, so the inverse is read off the same table:
// engine axis axis[i] = sign[i] * canonical axis i.
struct Mapping {
  int axis[3];
  float sign[3];
  float meters_per_unit;
  float det;        // det M: -1 for the left-handed engines
  Quat model_axes;  // a = quat(M B), see engine_frame.h
};

constexpr float kHalfSqrt2 = 0.70710678118654752440f;

const Mapping& MappingOf(EngineFrame frame) {
  static constexpr Mapping kCanonical{{0, 1, 2}, {1, 1, 1}, 1.0f, 1.0f, {0, 0, 0, 1}};
  static constexpr Mapping kUnity{{0, 1, 2}, {-1, 1, 1}, 1.0f, -1.0f, {0, 0, 0, 1}};
  static constexpr Mapping kUnreal{
      {0, 2, 1}, {1, 1, 1}, 0.01f, -1.0f, {0.0f, kHalfSqrt2, 0.0f, kHalfSqrt2}};
  switch (frame) {
    case EngineFrame::kUnity:
      return kUnity;
    case EngineFrame::kUnreal:
      return kUnreal;
    case EngineFrame::kCanonical:
      break;
  }
  return kCanonical;
}

float Get(const Vec3& v, int axis) { return axis == 0 ? v.x : (axis == 1 ? v.y : v.z); }
void Set(Vec3* v, int axis, float value) { (axis == 0 ? v->x : (axis == 1 ? v->y : v->z)) = value; }

// M v and M^-1 v (no scale).
Vec3 Forward(const Mapping& m, const Vec3& e) {
  return {m.sign[0] * Get(e, m.axis[0]), m.sign[1] * Get(e, m.axis[1]),
          m.sign[2] * Get(e, m.axis[2])};
}
Vec3 Backward(const Mapping& m, const Vec3& c) {
  Vec3 e;
  Set(&e, m.axis[0], m.sign[0] * c.x);
  Set(&e, m.axis[1], m.sign[1] * c.y);
  Set(&e, m.axis[2], m.sign[2] * c.z);
  return e;
}

Quat Conjugate(const Quat& q) { return {-q.x, -q.y, -q.z, q.w}; }

}  // namespace

const char* EngineFrameName(EngineFrame frame) {
  switch (frame) {
    case EngineFrame::kUnity:
      return "unity";
    case EngineFrame::kUnreal:
      return "unreal";
    case EngineFrame::kCanonical:
      break;
  }
  return "canonical";
}

float MetersPerUnit(EngineFrame frame) { return MappingOf(frame).meters_per_unit; }
bool IsMirrored(EngineFrame frame) { return MappingOf(frame).det < 0.0f; }

Vec3 ModelForward(EngineFrame frame) {
  return frame == EngineFrame::kUnreal ? Vec3{1, 0, 0} : Vec3{0, 0, 1};
}
Vec3 ModelUp(EngineFrame frame) {
  return frame == EngineFrame::kUnreal ? Vec3{0, 0, 1} : Vec3{0, 1, 0};
}
Vec3 ModelRight(EngineFrame frame) {
  switch (frame) {
    case EngineFrame::kUnity:
      return {1, 0, 0};
    case EngineFrame::kUnreal:
      return {0, 1, 0};
    case EngineFrame::kCanonical:
      break;
  }
  return {-1, 0, 0};
}

float LengthToCanonical(EngineFrame frame, float length) {
  return length * MappingOf(frame).meters_per_unit;
}
float LengthFromCanonical(EngineFrame frame, float length_m) {
  // Divide rather than multiply by the reciprocal: 1 / 0.01f is not exactly 100.
  return length_m / MappingOf(frame).meters_per_unit;
}

Vec3 PositionToCanonical(EngineFrame frame, const Vec3& p) {
  const Mapping& m = MappingOf(frame);
  Vec3 c = Forward(m, p);
  return {c.x * m.meters_per_unit, c.y * m.meters_per_unit, c.z * m.meters_per_unit};
}
Vec3 PositionFromCanonical(EngineFrame frame, const Vec3& p) {
  const Mapping& m = MappingOf(frame);
  Vec3 e = Backward(m, p);
  return {e.x / m.meters_per_unit, e.y / m.meters_per_unit, e.z / m.meters_per_unit};
}

Vec3 DirectionToCanonical(EngineFrame frame, const Vec3& d) { return Forward(MappingOf(frame), d); }
Vec3 DirectionFromCanonical(EngineFrame frame, const Vec3& d) {
  return Backward(MappingOf(frame), d);
}

Vec3 AngularVelocityToCanonical(EngineFrame frame, const Vec3& w) {
  const Mapping& m = MappingOf(frame);
  const Vec3 v = Forward(m, w);
  return {m.det * v.x, m.det * v.y, m.det * v.z};
}
Vec3 AngularVelocityFromCanonical(EngineFrame frame, const Vec3& w) {
  const Mapping& m = MappingOf(frame);
  const Vec3 v = Backward(m, w);
  return {m.det * v.x, m.det * v.y, m.det * v.z};
}

Quat RotationToCanonical(EngineFrame frame, const Quat& q) {
  const Mapping& m = MappingOf(frame);
  const Vec3 v = Forward(m, Vec3{q.x, q.y, q.z});
  return {m.det * v.x, m.det * v.y, m.det * v.z, q.w};
}
Quat RotationFromCanonical(EngineFrame frame, const Quat& q) {
  const Mapping& m = MappingOf(frame);
  const Vec3 v = Backward(m, Vec3{q.x, q.y, q.z});  // det(M^-1) = det(M)
  return {m.det * v.x, m.det * v.y, m.det * v.z, q.w};
}

Quat OrientationToCanonical(EngineFrame frame, const Quat& q) {
  const Mapping& m = MappingOf(frame);
  const Quat r = RotationToCanonical(frame, q);
  if (frame != EngineFrame::kUnreal) return r;  // model axes agree: a = identity
  return Multiply(r, m.model_axes);
}
Quat OrientationFromCanonical(EngineFrame frame, const Quat& q) {
  const Mapping& m = MappingOf(frame);
  if (frame != EngineFrame::kUnreal) return RotationFromCanonical(frame, q);
  return RotationFromCanonical(frame, Multiply(q, Conjugate(m.model_axes)));
}

Quat Multiply(const Quat& a, const Quat& b) {
  return {
      a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y, a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
      a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w, a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z};
}

Vec3 Rotate(const Quat& q, const Vec3& v) {
  const float n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  const float inv = n > 0.0f ? 1.0f / n : 0.0f;
  const float x = q.x * inv, y = q.y * inv, z = q.z * inv, w = n > 0.0f ? q.w * inv : 1.0f;
  // v' = v + 2 u x (u x v + w v), u = (x, y, z).
  const float cx = y * v.z - z * v.y + w * v.x;
  const float cy = z * v.x - x * v.z + w * v.y;
  const float cz = x * v.y - y * v.x + w * v.z;
  return {v.x + 2.0f * (y * cz - z * cy), v.y + 2.0f * (z * cx - x * cz),
          v.z + 2.0f * (x * cy - y * cx)};
}

}  // namespace footfall

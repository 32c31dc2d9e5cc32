// Engine frames: exact conversions between an engine's world frame and footfall's canonical frame
// (right-handed, +Y up, meters; a character's or foot's model axes: forward local +Z, up local +Y,
// right local -X). The server only ever sees the canonical frame; a Session opened with
// SessionOptions::frame converts every pose on the way out and every answer on the way back.
//
// The mappings (M maps engine axes to canonical axes, s is meters per engine unit):
//
//   kCanonical  glTF 2.0, Godot 4   identity. (Godot's MODEL_FRONT is +Z like glTF; its cameras
//                                    look down -Z, which does not concern feet.)
//   kUnity      left-handed, Y up,  canonical (x, y, z) = (-x, y, z) of Unity, s = 1.
//               +Z forward, +X right, meters.  Unity's model axes (forward +Z, up +Y, right +X)
//                                    land exactly on the canonical ones (+Z, +Y, -X). This is the
//                                    mapping of the Khronos UnityGLTF and Unity glTFast importers
//                                    and exporters, so a level exported from Unity to glTF and
//                                    loaded on the server lines up with the poses this client
//                                    sends. (Flipping Z instead, as UniVRM does for VRM 0 models
//                                    that face -Z, would turn Unity's forward into canonical -Z
//                                    and misplace such a level.)
//   kUnreal     left-handed, Z up,  canonical (x, y, z) = 0.01 * (X, Z, Y) of Unreal, s = 0.01
//               +X forward, +Y right, (Unreal's own glTF exporter: swap Y and Z, centimeters to
//               centimeters.            meters). Unreal forward +X -> canonical +X, right +Y ->
//                                    canonical +Z, up +Z -> canonical +Y. So an Unreal character
//                                    walking +X walks canonical +X with canonical +Z on its right,
//                                    like the demo level's lanes.
//
// Both engine mappings are reflections (det M = -1): a left-handed frame becomes a right-handed
// one, and "right = up x forward" in the engine becomes "right = forward x up" in canonical.
//
// What converts how:
//   * Positions, displacements, velocities: p_c = s * M p_e. Lengths: l_c = s * l_e.
//   * Directions and surface normals (unit, no unit of length): n_c = M n_e. A ground normal
//     points from the surface to the side the feet stand on; a mirror keeps that side, so it
//     converts like any direction.
//   * Rotation operators (RotationToCanonical): R_c = M R_e M^-1, so that a rotation turning
//     engine vector a into b turns M a into M b. For q = (v, w) = (sin(t/2) n, cos(t/2)):
//       M R(q) M^-1 (M a) = M [a cos t + (n x a) sin t + n (n.a)(1 - cos t)]
//                         = b cos t + det(M) (M n x b) sin t + M n (M n . b)(1 - cos t),  b = M a
//     because an orthogonal M maps cross products as M(n x a) = det(M) (M n x M a). That is the
//     rotation by t about n' = det(M) M n (the projection term is unchanged since det(M)^2 = 1):
//     the axis is an axial vector, mirrored and then negated by a reflection. Hence
//       q_c = (det(M) M v, w):  Unity (x, -y, -z, w),  Unreal (-X, -Z, -Y, W).
//   * Orientations of characters and feet (OrientationToCanonical): R_c = M R_e B, where B maps
//     the canonical model axes onto the engine's model axes, so that the canonical model axes of
//     R_c point where the engine's model axes of R_e point: R_c (0, 0, 1) = M (R_e forward_e).
//     Written as q_c = RotationToCanonical(q_e) * a with a = quat(M B), a proper rotation:
//       kCanonical, kUnity  a = identity (the model axes already agree);
//       kUnreal             a = +90 degrees about canonical +Y = (0, sin 45, 0, cos 45)
//                           (canonical forward +Z -> +X = Unreal forward, -X -> +Z = right).
//     A Session converts FootPose::ankle_rotation, CharacterPose::root_rotation and
//     FootCorrection::ik_rotation as orientations: an engine foot whose model up is along its
//     engine ground normal comes back from the solver with that same model up.
//
// All functions are pure, thread-safe, and exact up to float rounding: a round trip returns the
// input within a few ulp (Unreal lengths: one multiply by 0.01 and one by 100).
#pragma once

#include "footfall/export.h"
#include "footfall/types.h"

namespace footfall {

enum class EngineFrame {
  kCanonical = 0,  // glTF 2.0 / Godot 4: right-handed, +Y up, meters
  kUnity = 1,      // left-handed, +Y up, +Z forward, +X right, meters
  kUnreal = 2,     // left-handed, +Z up, +X forward, +Y right, centimeters
};
inline constexpr EngineFrame kGltfFrame = EngineFrame::kCanonical;
inline constexpr EngineFrame kGodotFrame = EngineFrame::kCanonical;

// "canonical", "unity", "unreal".
FOOTFALL_API const char* EngineFrameName(EngineFrame frame);
// Meters per engine length unit: 1 (canonical, Unity), 0.01 (Unreal).
FOOTFALL_API float MetersPerUnit(EngineFrame frame);
// The engine's model axes in its own frame (Unity: forward +Z, up +Y, right +X; Unreal: forward
// +X, up +Z, right +Y; canonical: forward +Z, up +Y, right -X).
FOOTFALL_API Vec3 ModelForward(EngineFrame frame);
FOOTFALL_API Vec3 ModelUp(EngineFrame frame);
FOOTFALL_API Vec3 ModelRight(EngineFrame frame);

// Lengths: engine units <-> meters.
FOOTFALL_API float LengthToCanonical(EngineFrame frame, float length);
FOOTFALL_API float LengthFromCanonical(EngineFrame frame, float length_m);
// Positions, displacements and velocities (scaled by MetersPerUnit).
FOOTFALL_API Vec3 PositionToCanonical(EngineFrame frame, const Vec3& p);
FOOTFALL_API Vec3 PositionFromCanonical(EngineFrame frame, const Vec3& p);
// Directions and normals (axes only, never scaled).
FOOTFALL_API Vec3 DirectionToCanonical(EngineFrame frame, const Vec3& d);
FOOTFALL_API Vec3 DirectionFromCanonical(EngineFrame frame, const Vec3& d);
// Rotation operators: q_c = (det(M) M v, w) (see the header comment).
FOOTFALL_API Quat RotationToCanonical(EngineFrame frame, const Quat& q);
FOOTFALL_API Quat RotationFromCanonical(EngineFrame frame, const Quat& q);
// Angular velocities (axial vectors, rad/s, never scaled): w_c = det(M) M w_e.
FOOTFALL_API Vec3 AngularVelocityToCanonical(EngineFrame frame, const Vec3& w);
FOOTFALL_API Vec3 AngularVelocityFromCanonical(EngineFrame frame, const Vec3& w);
// Orientations of characters and feet (model axes follow the engine's convention).
FOOTFALL_API Quat OrientationToCanonical(EngineFrame frame, const Quat& q);
FOOTFALL_API Quat OrientationFromCanonical(EngineFrame frame, const Quat& q);
// Whether the mapping mirrors (det M = -1): triangle winding then reverses. UploadLevel keeps
// "counter-clockwise seen from the front" by swapping two indices of every triangle.
FOOTFALL_API bool IsMirrored(EngineFrame frame);

// Quaternion helpers, any frame: a * b (apply b, then a); q applied to v (q is normalized first,
// so a slightly non-unit q still rotates without scaling).
FOOTFALL_API Quat Multiply(const Quat& a, const Quat& b);
FOOTFALL_API Vec3 Rotate(const Quat& q, const Vec3& v);

}  // namespace footfall

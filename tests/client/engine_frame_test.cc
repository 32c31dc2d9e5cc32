// Engine-frame conversions (footfall/engine_frame.h) on their own: the documented axis mappings,
// exact round trips, rotations and orientations consistent with the vectors they turn, and
// handedness. Rotations are checked against an independent rotation-matrix formula.
#include "footfall/engine_frame.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace footfall {
namespace {

constexpr EngineFrame kAllFrames[] = {EngineFrame::kCanonical, EngineFrame::kUnity,
                                      EngineFrame::kUnreal};
constexpr EngineFrame kMirroredFrames[] = {EngineFrame::kUnity, EngineFrame::kUnreal};

// R(q) applied to v, from the rotation matrix of a unit quaternion (not the library's Rotate).
Vec3 MatrixRotate(const Quat& q, const Vec3& v) {
  const float x = q.x, y = q.y, z = q.z, w = q.w;
  return {(1 - 2 * (y * y + z * z)) * v.x + 2 * (x * y - z * w) * v.y + 2 * (x * z + y * w) * v.z,
          2 * (x * y + z * w) * v.x + (1 - 2 * (x * x + z * z)) * v.y + 2 * (y * z - x * w) * v.z,
          2 * (x * z - y * w) * v.x + 2 * (y * z + x * w) * v.y + (1 - 2 * (x * x + y * y)) * v.z};
}
Vec3 Cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
Vec3 Neg(const Vec3& v) { return {-v.x, -v.y, -v.z}; }

void ExpectNear(const Vec3& a, const Vec3& b, float tolerance, const char* what) {
  EXPECT_NEAR(a.x, b.x, tolerance) << what;
  EXPECT_NEAR(a.y, b.y, tolerance) << what;
  EXPECT_NEAR(a.z, b.z, tolerance) << what;
}
void ExpectEq(const Vec3& a, const Vec3& b) {
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.z, b.z);
}
// q and -q are the same rotation: compare up to sign.
void ExpectSameRotation(const Quat& a, const Quat& b, float tolerance) {
  const float sign = (a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w) < 0 ? -1.0f : 1.0f;
  EXPECT_NEAR(a.x, sign * b.x, tolerance);
  EXPECT_NEAR(a.y, sign * b.y, tolerance);
  EXPECT_NEAR(a.z, sign * b.z, tolerance);
  EXPECT_NEAR(a.w, sign * b.w, tolerance);
}

class Samples {
 public:
  Vec3 Vector(float scale) {
    std::uniform_real_distribution<float> u(-scale, scale);
    return {u(random_), u(random_), u(random_)};
  }
  Vec3 Direction() {
    std::normal_distribution<float> n;
    Vec3 v{n(random_), n(random_), n(random_)};
    const float l = std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
    return {v.x / l, v.y / l, v.z / l};
  }
  Quat Rotation() {
    std::normal_distribution<float> n;
    Quat q{n(random_), n(random_), n(random_), n(random_)};
    const float l = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
    return {q.x / l, q.y / l, q.z / l, q.w / l};
  }

 private:
  std::mt19937 random_{20240611};
};

TEST(EngineFrame, UnityMirrorsXLikeTheGltfImportersAndKeepsMeters) {
  ExpectEq(PositionToCanonical(EngineFrame::kUnity, {1, 2, 3}), {-1, 2, 3});
  ExpectEq(DirectionToCanonical(EngineFrame::kUnity, {0, 0, 1}), {0, 0, 1});  // forward stays
  const Quat q = RotationToCanonical(EngineFrame::kUnity, {0.1f, 0.2f, 0.3f, 0.927f});
  EXPECT_EQ(q.x, 0.1f);
  EXPECT_EQ(q.y, -0.2f);
  EXPECT_EQ(q.z, -0.3f);
  EXPECT_EQ(q.w, 0.927f);
  EXPECT_EQ(MetersPerUnit(EngineFrame::kUnity), 1.0f);
}

TEST(EngineFrame, UnrealSwapsYAndZLikeItsGltfExporterAndConvertsCentimeters) {
  ExpectNear(PositionToCanonical(EngineFrame::kUnreal, {100, 200, 300}), {1, 3, 2}, 1e-6f, "pos");
  ExpectEq(DirectionToCanonical(EngineFrame::kUnreal, {0, 0, 1}), {0, 1, 0});  // up is up
  ExpectEq(DirectionToCanonical(EngineFrame::kUnreal, {1, 0, 0}), {1, 0, 0});  // forward
  ExpectEq(DirectionToCanonical(EngineFrame::kUnreal, {0, 1, 0}), {0, 0, 1});  // right
  const Quat q = RotationToCanonical(EngineFrame::kUnreal, {0.1f, 0.2f, 0.3f, 0.927f});
  EXPECT_EQ(q.x, -0.1f);
  EXPECT_EQ(q.y, -0.3f);
  EXPECT_EQ(q.z, -0.2f);
  EXPECT_EQ(q.w, 0.927f);
  EXPECT_FLOAT_EQ(LengthToCanonical(EngineFrame::kUnreal, 250.0f), 2.5f);
}

TEST(EngineFrame, CanonicalIsTheIdentity) {
  Samples s;
  for (int i = 0; i < 100; ++i) {
    const Vec3 p = s.Vector(100);
    const Quat q = s.Rotation();
    ExpectEq(PositionToCanonical(EngineFrame::kCanonical, p), p);
    const Quat o = OrientationToCanonical(EngineFrame::kCanonical, q);
    EXPECT_EQ(o.x, q.x);
    EXPECT_EQ(o.y, q.y);
    EXPECT_EQ(o.z, q.z);
    EXPECT_EQ(o.w, q.w);
  }
}

TEST(EngineFrame, RoundTripsAreExactWithinFloatPrecision) {
  Samples s;
  for (EngineFrame frame : kAllFrames) {
    SCOPED_TRACE(EngineFrameName(frame));
    for (int i = 0; i < 1000; ++i) {
      const Vec3 p = s.Vector(5000.0f);
      const Vec3 p2 = PositionFromCanonical(frame, PositionToCanonical(frame, p));
      // Unreal: one multiply by 0.01 and one divide by it: within 2 ulp of the value.
      ExpectNear(p2, p, 2.5e-7f * 5000.0f, "position");
      const Vec3 d = s.Direction();
      ExpectEq(DirectionFromCanonical(frame, DirectionToCanonical(frame, d)), d);
      const Quat q = s.Rotation();
      const Quat r = RotationFromCanonical(frame, RotationToCanonical(frame, q));
      EXPECT_EQ(r.x, q.x);
      EXPECT_EQ(r.y, q.y);
      EXPECT_EQ(r.z, q.z);
      EXPECT_EQ(r.w, q.w);
      // Unreal orientations go through one quaternion product each way.
      ExpectSameRotation(OrientationFromCanonical(frame, OrientationToCanonical(frame, q)), q,
                         1e-6f);
      ExpectSameRotation(OrientationToCanonical(frame, OrientationFromCanonical(frame, q)), q,
                         1e-6f);
    }
  }
}

TEST(EngineFrame, RotateAgreesWithTheRotationMatrix) {
  Samples s;
  for (int i = 0; i < 1000; ++i) {
    const Quat q = s.Rotation();
    const Vec3 v = s.Vector(10);
    ExpectNear(Rotate(q, v), MatrixRotate(q, v), 1e-5f, "rotate");
  }
}

// M R_e M^-1 applied to M a is M (R_e a): a converted rotation turns converted vectors the way
// the engine turns its own. This is where det(M) = -1 (the axial vector part) matters.
TEST(EngineFrame, AConvertedRotationTurnsConvertedVectorsLikeTheEngineDoes) {
  Samples s;
  for (EngineFrame frame : kAllFrames) {
    SCOPED_TRACE(EngineFrameName(frame));
    for (int i = 0; i < 1000; ++i) {
      const Quat q = s.Rotation();
      const Vec3 a = s.Direction();
      const Vec3 engine_turned = DirectionToCanonical(frame, MatrixRotate(q, a));
      const Vec3 canonical_turned =
          MatrixRotate(RotationToCanonical(frame, q), DirectionToCanonical(frame, a));
      ExpectNear(canonical_turned, engine_turned, 1e-5f, "rotated direction");
    }
  }
}

// An orientation's canonical model axes (forward +Z, up +Y, right -X) point where the engine's
// model axes of the engine orientation point.
TEST(EngineFrame, AConvertedOrientationKeepsTheMeaningOfTheModelAxes) {
  Samples s;
  for (EngineFrame frame : kAllFrames) {
    SCOPED_TRACE(EngineFrameName(frame));
    for (int i = 0; i < 1000; ++i) {
      const Quat q = s.Rotation();
      const Quat c = OrientationToCanonical(frame, q);
      ExpectNear(MatrixRotate(c, {0, 0, 1}),
                 DirectionToCanonical(frame, MatrixRotate(q, ModelForward(frame))), 1e-5f,
                 "forward");
      ExpectNear(MatrixRotate(c, {0, 1, 0}),
                 DirectionToCanonical(frame, MatrixRotate(q, ModelUp(frame))), 1e-5f, "up");
      ExpectNear(MatrixRotate(c, {-1, 0, 0}),
                 DirectionToCanonical(frame, MatrixRotate(q, ModelRight(frame))), 1e-5f, "right");
      // And back: the engine's model axes point where the canonical ones did.
      const Quat e = OrientationFromCanonical(frame, q);
      ExpectNear(MatrixRotate(e, ModelUp(frame)),
                 DirectionFromCanonical(frame, MatrixRotate(q, {0, 1, 0})), 1e-5f, "up back");
    }
  }
}

// Unity and Unreal are left-handed (right = up x forward); the mapping is a mirror (it flips
// cross products) that lands on right-handed canonical axes (right = forward x up).
TEST(EngineFrame, LeftHandedEnginesBecomeTheRightHandedCanonicalFrame) {
  Samples s;
  for (EngineFrame frame : kMirroredFrames) {
    SCOPED_TRACE(EngineFrameName(frame));
    EXPECT_TRUE(IsMirrored(frame));
    ExpectEq(Cross(ModelUp(frame), ModelForward(frame)), ModelRight(frame));
    const Vec3 forward = DirectionToCanonical(frame, ModelForward(frame));
    const Vec3 up = DirectionToCanonical(frame, ModelUp(frame));
    ExpectEq(up, {0, 1, 0});
    ExpectEq(Cross(forward, up), DirectionToCanonical(frame, ModelRight(frame)));
    for (int i = 0; i < 100; ++i) {
      const Vec3 a = s.Direction(), b = s.Direction();
      ExpectNear(DirectionToCanonical(frame, Cross(a, b)),
                 Neg(Cross(DirectionToCanonical(frame, a), DirectionToCanonical(frame, b))), 1e-6f,
                 "cross");
    }
  }
  EXPECT_FALSE(IsMirrored(EngineFrame::kCanonical));
  ExpectEq(Cross(ModelForward(EngineFrame::kCanonical), ModelUp(EngineFrame::kCanonical)),
           ModelRight(EngineFrame::kCanonical));
}

// A character that turns to its right in the engine (Unity: +90 degrees about +Y; Unreal: +90
// degrees about +Z, both clockwise seen from above) has turned to its right in canonical too.
TEST(EngineFrame, ATurnToTheRightInTheEngineIsATurnToTheRightInCanonical) {
  const float h = std::sqrt(0.5f);
  struct Case {
    EngineFrame frame;
    Quat yaw_right;
  } cases[] = {{EngineFrame::kUnity, {0, h, 0, h}}, {EngineFrame::kUnreal, {0, 0, h, h}}};
  for (const Case& c : cases) {
    SCOPED_TRACE(EngineFrameName(c.frame));
    // In the engine: the new forward is the old right.
    ExpectNear(MatrixRotate(c.yaw_right, ModelForward(c.frame)), ModelRight(c.frame), 1e-6f,
               "engine");
    // In canonical: the same, for the converted orientations.
    const Quat before = OrientationToCanonical(c.frame, Quat{});
    const Quat after = OrientationToCanonical(c.frame, c.yaw_right);
    const Vec3 right_before = Cross(MatrixRotate(before, {0, 0, 1}), Vec3{0, 1, 0});
    ExpectNear(MatrixRotate(after, {0, 0, 1}), right_before, 1e-6f, "canonical");
  }
  // Unreal at identity faces canonical +X with canonical +Z on its right (the demo lanes).
  ExpectNear(MatrixRotate(OrientationToCanonical(EngineFrame::kUnreal, Quat{}), {0, 0, 1}),
             {1, 0, 0}, 1e-6f, "unreal forward");
}

// A ground normal points to the side the feet stand on; a mirror keeps that side.
TEST(EngineFrame, UpFacingNormalsStayUpFacing) {
  Samples s;
  for (EngineFrame frame : kAllFrames) {
    for (int i = 0; i < 100; ++i) {
      Vec3 n = s.Direction();
      const Vec3 up = ModelUp(frame);
      const float along = n.x * up.x + n.y * up.y + n.z * up.z;
      if (along < 0) n = Neg(n);
      EXPECT_GE(DirectionToCanonical(frame, n).y, 0.0f);
    }
  }
}

}  // namespace
}  // namespace footfall

// The foot's ground-aligned rotation: its up is the ground's, its heading the animated foot's,
// for every heading (around +-180 degrees too, where a matrix conversion picks another
// component) and every tilt below 90 degrees.
#include "server/core/foot_rotation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <glm/geometric.hpp>
#include <random>

#include "server/core/conventions.h"

namespace footfall::testing {
namespace {

constexpr float kPi = 3.14159265358979f;

// The rotation's defining basis (foot_rotation.h): +Y to `up`, +Z to the heading carried onto
// the plane perpendicular to `up` along the vertical.
void ExpectGroundAligned(const glm::vec3& up, const glm::vec3& flat_forward) {
  const glm::quat q = core::GroundAlignedRotation(up, flat_forward);
  const glm::vec3 lateral = glm::cross(flat_forward, core::kUp);
  const glm::vec3 z = glm::normalize(glm::cross(up, lateral));
  const glm::vec3 x = glm::cross(up, z);
  EXPECT_NEAR(glm::length(q), 1.0f, 1e-5f);
  const glm::vec3 qy = q * glm::vec3(0, 1, 0), qz = q * glm::vec3(0, 0, 1),
                  qx = q * glm::vec3(1, 0, 0);
  EXPECT_LT(glm::distance(qy, up), 1e-5f) << "up " << up.x << " " << up.y << " " << up.z;
  EXPECT_LT(glm::distance(qz, z), 1e-5f) << "forward " << flat_forward.x << " " << flat_forward.z;
  EXPECT_LT(glm::distance(qx, x), 1e-5f);
}

TEST(FootRotationTest, FlatGroundGivesTheHeadingAlone) {
  for (float yaw_deg : {0.0f, 45.0f, 90.0f, 179.9f, 180.0f, -179.9f, -90.0f}) {
    const float yaw = yaw_deg * kPi / 180.0f;
    const glm::vec3 forward(std::sin(yaw), 0.0f, std::cos(yaw));
    const glm::quat q = core::GroundAlignedRotation(core::kUp, forward);
    const glm::quat expected = glm::angleAxis(yaw, core::kUp);
    EXPECT_NEAR(std::abs(glm::dot(q, expected)), 1.0f, 1e-6f) << yaw_deg;
  }
}

TEST(FootRotationTest, EveryHeadingAndTiltKeepsTheGroundsUpAndTheHeading) {
  std::mt19937 random(11);
  std::uniform_real_distribution<float> angle(-kPi, kPi);
  std::uniform_real_distribution<float> tilt(0.0f, 89.0f * kPi / 180.0f);
  for (int i = 0; i < 2000; ++i) {
    // Headings near +-180 degrees a quarter of the time.
    const float yaw = i % 4 == 0 ? kPi + angle(random) * 1e-3f : angle(random);
    const glm::vec3 forward(std::sin(yaw), 0.0f, std::cos(yaw));
    const float downhill = angle(random), t = tilt(random);
    const glm::vec3 up(std::sin(t) * std::cos(downhill), std::cos(t),
                       std::sin(t) * std::sin(downhill));
    ExpectGroundAligned(up, forward);
  }
}

TEST(FootRotationTest, PitchAndRollOfTheSameSlope) {
  const glm::vec3 up = glm::normalize(glm::vec3(0.0f, 1.0f, -0.5f));  // rises toward +Z
  ExpectGroundAligned(up, glm::vec3(0, 0, 1));                        // uphill: pitch only
  ExpectGroundAligned(up, glm::vec3(0, 0, -1));                       // downhill
  ExpectGroundAligned(up, glm::vec3(1, 0, 0));                        // across: roll only
  const glm::quat uphill = core::GroundAlignedRotation(up, glm::vec3(0, 0, 1));
  EXPECT_GT((uphill * glm::vec3(0, 0, 1)).y, 0.4f);  // toes up the slope
}

}  // namespace
}  // namespace footfall::testing

// SolverSettings::Validate: the defaults pass, and each rule refuses one bad field at a time
// with a message that names the field (with its prefix) and the value.
#include "server/core/settings.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace footfall::core {
namespace {

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

TEST(SettingsTest, DefaultsAreValid) { EXPECT_TRUE(SolverSettings{}.Validate("settings.").ok()); }

TEST(SettingsTest, MessageNamesThePrefixedFieldTheValueAndTheRange) {
  SolverSettings settings;
  settings.foot_height_m = 7.0f;
  const Status status = settings.Validate("settings.");
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(status.message(), "settings.foot_height_m is 7 (must be within [0, 0.5])");
  EXPECT_EQ(settings.Validate("characters[3].settings.").message(),
            "characters[3].settings.foot_height_m is 7 (must be within [0, 0.5])");
  EXPECT_EQ(settings.Validate().message(), "foot_height_m is 7 (must be within [0, 0.5])");
}

struct BadField {
  const char* field;
  std::function<void(SolverSettings&)> spoil;
  const char* value_text;  // how the bad value must appear in the message
};

// Knock out one field at a time; every rule of settings.h appears here.
std::vector<BadField> BadFields() {
  return {
      {"algorithm", [](SolverSettings& s) { s.algorithm = static_cast<Algorithm>(7); }, "7"},
      {"foot_height_m", [](SolverSettings& s) { s.foot_height_m = -0.01f; }, "-0.01"},
      {"foot_height_m", [](SolverSettings& s) { s.foot_height_m = kNan; }, "nan"},
      {"toe_height_m", [](SolverSettings& s) { s.toe_height_m = 0.6f; }, "0.6"},
      {"ray_start_above_m", [](SolverSettings& s) { s.ray_start_above_m = 0.0f; }, "0"},
      {"ray_start_above_m", [](SolverSettings& s) { s.ray_start_above_m = kInf; }, "inf"},
      {"ray_length_below_m", [](SolverSettings& s) { s.ray_length_below_m = 5.5f; }, "5.5"},
      {"probe_count", [](SolverSettings& s) { s.probe_count = 4; }, "4"},
      {"probe_count", [](SolverSettings& s) { s.probe_count = 0; }, "0"},
      {"probe_heel_offset_m", [](SolverSettings& s) { s.probe_heel_offset_m = -1.0f; }, "-1"},
      {"probe_ball_offset_m", [](SolverSettings& s) { s.probe_ball_offset_m = 0.51f; }, "0.51"},
      {"probe_side_offset_m", [](SolverSettings& s) { s.probe_side_offset_m = kNan; }, "nan"},
      {"max_foot_angle_deg", [](SolverSettings& s) { s.max_foot_angle_deg = 90.0f; }, "90"},
      {"smoothing_hz", [](SolverSettings& s) { s.smoothing_hz = -1.0f; }, "-1"},
      {"lock_release_distance_m", [](SolverSettings& s) { s.lock_release_distance_m = 0.0f; }, "0"},
      {"lock_blend_time_s", [](SolverSettings& s) { s.lock_blend_time_s = 2.5f; }, "2.5"},
      {"pelvis_max_offset_m", [](SolverSettings& s) { s.pelvis_max_offset_m = 1.5f; }, "1.5"},
      {"pelvis_max_speed_mps", [](SolverSettings& s) { s.pelvis_max_speed_mps = 0.0f; }, "0"},
      {"step_min_height_m", [](SolverSettings& s) { s.step_min_height_m = -0.1f; }, "-0.1"},
      {"step_max_height_m", [](SolverSettings& s) { s.step_max_height_m = 0.05f; }, "0.05"},
      {"step_max_height_m", [](SolverSettings& s) { s.step_max_height_m = 2.1f; }, "2.1"},
      {"contact_height_m", [](SolverSettings& s) { s.contact_height_m = kNan; }, "nan"},
      {"contact_release_height_m", [](SolverSettings& s) { s.contact_release_height_m = 0.03f; },
       "0.03"},
      {"contact_speed_mps", [](SolverSettings& s) { s.contact_speed_mps = 21.0f; }, "21"},
      {"contact_release_speed_mps", [](SolverSettings& s) { s.contact_release_speed_mps = 0.2f; },
       "0.2"},
      {"capsule_radius_m", [](SolverSettings& s) { s.capsule_radius_m = 0.0f; }, "0"},
      {"step_look_ahead_s", [](SolverSettings& s) { s.step_look_ahead_s = -0.5f; }, "-0.5"},
      {"leg_length_m", [](SolverSettings& s) { s.leg_length_m = 3.5f; }, "3.5"},
      {"planted_max_speed_mps", [](SolverSettings& s) { s.planted_max_speed_mps = 0.0f; }, "0"},
  };
}

TEST(SettingsTest, EachBadFieldIsRefusedByName) {
  for (const BadField& bad : BadFields()) {
    SolverSettings settings;
    bad.spoil(settings);
    const Status status = settings.Validate("settings.");
    ASSERT_FALSE(status.ok()) << bad.field;
    EXPECT_EQ(status.code(), StatusCode::kInvalidArgument) << bad.field;
    const std::string expected = std::string("settings.") + bad.field + " is " + bad.value_text;
    EXPECT_EQ(status.message().rfind(expected, 0), 0u)
        << "expected a message starting with '" << expected << "', got '" << status.message()
        << "'";
  }
}

TEST(SettingsTest, PairedRangesNameTheirLowerField) {
  SolverSettings settings;
  settings.step_max_height_m = settings.step_min_height_m;  // must be strictly above
  EXPECT_EQ(settings.Validate("settings.").message(),
            "settings.step_max_height_m is 0.05 (must be within (0.05, 2], above "
            "step_min_height_m)");
  settings = SolverSettings{};
  settings.contact_height_m = 0.5f;  // now above the release height
  EXPECT_EQ(settings.Validate("settings.").message(),
            "settings.contact_release_height_m is 0.05 (must be within (0.5, 2], above "
            "contact_height_m)");
}

TEST(SettingsTest, ProbeCountAcceptsOneThreeAndFive) {
  for (uint32_t count : {1u, 3u, 5u}) {
    SolverSettings settings;
    settings.probe_count = count;
    EXPECT_TRUE(settings.Validate().ok()) << count;
  }
  SolverSettings settings;
  settings.probe_count = 2;
  EXPECT_EQ(settings.Validate("s.").message(), "s.probe_count is 2 (must be 1, 3 or 5)");
}

TEST(SettingsTest, ClosedEndsAreAcceptedAndOpenEndsRefused) {
  SolverSettings settings;
  settings.foot_height_m = 0.0f;
  settings.toe_height_m = 0.5f;
  settings.max_foot_angle_deg = 89.0f;
  settings.smoothing_hz = 0.0f;
  settings.lock_blend_time_s = 0.0f;
  settings.pelvis_max_offset_m = 0.0f;
  settings.step_look_ahead_s = 2.0f;
  EXPECT_TRUE(settings.Validate().ok()) << settings.Validate().message();
  settings.leg_length_m = 0.0f;  // (0, 3]
  EXPECT_FALSE(settings.Validate().ok());
}

}  // namespace
}  // namespace footfall::core

#include "server/core/settings.h"

#include <charconv>
#include <cmath>
#include <string>
#include <system_error>

namespace footfall::core {
namespace {

// Shortest text that reads back as the same float: 0.08f prints "0.08", not "0.0799999982".
std::string FormatFloat(float value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buffer[32];
  const auto [end, error] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  if (error != std::errc()) return "?";
  return std::string(buffer, end);
}

// One range rule: [lo, hi] when both ends are closed, (lo, hi] when `open_low`. NaN fails every
// rule because every comparison with NaN is false. `low_name`, when set, says that the lower
// bound is another field's value ("above step_min_height_m").
class RangeChecker {
 public:
  explicit RangeChecker(const char* prefix) : prefix_(prefix) {}

  void Check(const char* field, float value, float lo, float hi, bool open_low = false,
             const char* low_name = nullptr) {
    if (!status_.ok()) return;
    const bool above_low = open_low ? value > lo : value >= lo;
    if (above_low && value <= hi) return;
    std::string message = std::string(prefix_) + field + " is " + FormatFloat(value) +
                          " (must be within " + (open_low ? "(" : "[") + FormatFloat(lo) + ", " +
                          FormatFloat(hi) + "]";
    if (low_name != nullptr) message += std::string(", above ") + low_name;
    message += ")";
    status_ = InvalidArgument(std::move(message));
  }

  void Fail(std::string message) {
    if (status_.ok()) status_ = InvalidArgument(std::string(prefix_) + std::move(message));
  }

  const Status& status() const { return status_; }

 private:
  const char* prefix_;
  Status status_;
};

}  // namespace

Status SolverSettings::Validate(const char* prefix) const {
  if (prefix == nullptr) prefix = "";
  RangeChecker check(prefix);

  if (algorithm != Algorithm::kAnkle && algorithm != Algorithm::kToes) {
    check.Fail("algorithm is " + std::to_string(static_cast<int>(algorithm)) +
               " (must be kAnkle (0) or kToes (1))");
  }
  check.Check("foot_height_m", foot_height_m, 0.0f, 0.5f);
  check.Check("toe_height_m", toe_height_m, 0.0f, 0.5f);
  check.Check("ray_start_above_m", ray_start_above_m, 0.0f, 5.0f, /*open_low=*/true);
  check.Check("ray_length_below_m", ray_length_below_m, 0.0f, 5.0f, /*open_low=*/true);
  if (check.status().ok() && probe_count != 1 && probe_count != 3 && probe_count != 5) {
    check.Fail("probe_count is " + std::to_string(probe_count) + " (must be 1, 3 or 5)");
  }
  check.Check("probe_heel_offset_m", probe_heel_offset_m, 0.0f, 0.5f);
  check.Check("probe_ball_offset_m", probe_ball_offset_m, 0.0f, 0.5f);
  check.Check("probe_side_offset_m", probe_side_offset_m, 0.0f, 0.5f);
  check.Check("max_foot_angle_deg", max_foot_angle_deg, 0.0f, 89.0f);
  check.Check("smoothing_hz", smoothing_hz, 0.0f, 1000.0f);
  check.Check("lock_release_distance_m", lock_release_distance_m, 0.0f, 2.0f, /*open_low=*/true);
  check.Check("lock_blend_time_s", lock_blend_time_s, 0.0f, 2.0f);
  check.Check("pelvis_max_offset_m", pelvis_max_offset_m, 0.0f, 1.0f);
  check.Check("pelvis_max_speed_mps", pelvis_max_speed_mps, 0.0f, 20.0f, /*open_low=*/true);
  check.Check("step_min_height_m", step_min_height_m, 0.0f, 2.0f);
  check.Check("step_max_height_m", step_max_height_m, step_min_height_m, 2.0f, /*open_low=*/true,
              "step_min_height_m");
  check.Check("contact_height_m", contact_height_m, 0.0f, 1.0f);
  check.Check("contact_release_height_m", contact_release_height_m, contact_height_m, 2.0f,
              /*open_low=*/true, "contact_height_m");
  check.Check("contact_speed_mps", contact_speed_mps, 0.0f, 20.0f);
  check.Check("contact_release_speed_mps", contact_release_speed_mps, contact_speed_mps, 50.0f,
              /*open_low=*/true, "contact_speed_mps");
  check.Check("capsule_radius_m", capsule_radius_m, 0.0f, 2.0f, /*open_low=*/true);
  check.Check("step_look_ahead_s", step_look_ahead_s, 0.0f, 2.0f);
  check.Check("leg_length_m", leg_length_m, 0.0f, 3.0f, /*open_low=*/true);
  check.Check("planted_max_speed_mps", planted_max_speed_mps, 0.0f, 20.0f, /*open_low=*/true);
  return check.status();
}

}  // namespace footfall::core

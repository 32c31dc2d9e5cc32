/* Every solver setting of the C ABI reaches the server, as the field it names: a C99 program on
 * footfall.h alone. For each FF_SET_* bit it sends a frame whose settings carry that one field
 * out of range and expects the server's FF_INVALID_ARGUMENT naming exactly that field (so a bit
 * wired to the wrong field, or dropped on the way, fails); the fields without a range (masks,
 * switches) and one ranged field are checked by their effect on the answer; the per-foot hip
 * and leg length and the per-character override by the errors they draw when out of range.
 * Usage: footfall_c_abi_settings HOST:PORT. Prints "c_abi_settings: ok" and exits 0. */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "footfall/footfall.h"

#define CHECK(condition, what)                                                  \
  do {                                                                          \
    if (!(condition)) {                                                         \
      fprintf(stderr, "c_abi_settings: %s failed (line %d)\n", what, __LINE__); \
      return 1;                                                                 \
    }                                                                           \
  } while (0)

typedef struct ranged_setting {
  uint32_t bit;
  size_t offset; /* of a float member of ff_solver_settings */
  const char* name;
} ranged_setting;

#define RANGED(bit, field) \
  { bit, offsetof(ff_solver_settings, field), #field }

/* Every float setting; -1 is out of range for each (all their ranges start at 0 or above). */
static const ranged_setting kRanged[] = {
    RANGED(FF_SET_FOOT_HEIGHT, foot_height_m),
    RANGED(FF_SET_TOE_HEIGHT, toe_height_m),
    RANGED(FF_SET_RAY_START_ABOVE, ray_start_above_m),
    RANGED(FF_SET_RAY_LENGTH_BELOW, ray_length_below_m),
    RANGED(FF_SET_MAX_FOOT_ANGLE, max_foot_angle_deg),
    RANGED(FF_SET_SMOOTHING, smoothing_hz),
    RANGED(FF_SET_LOCK_RELEASE_DISTANCE, lock_release_distance_m),
    RANGED(FF_SET_PELVIS_MAX_OFFSET, pelvis_max_offset_m),
    RANGED(FF_SET_LEG_LENGTH, leg_length_m),
    RANGED(FF_SET_PROBE_HEEL_OFFSET, probe_heel_offset_m),
    RANGED(FF_SET_PROBE_BALL_OFFSET, probe_ball_offset_m),
    RANGED(FF_SET_PROBE_SIDE_OFFSET, probe_side_offset_m),
    RANGED(FF_SET_LOCK_BLEND_TIME, lock_blend_time_s),
    RANGED(FF_SET_PELVIS_MAX_SPEED, pelvis_max_speed_mps),
    RANGED(FF_SET_STEP_MIN_HEIGHT, step_min_height_m),
    RANGED(FF_SET_STEP_MAX_HEIGHT, step_max_height_m),
    RANGED(FF_SET_CONTACT_HEIGHT, contact_height_m),
    RANGED(FF_SET_CONTACT_RELEASE_HEIGHT, contact_release_height_m),
    RANGED(FF_SET_CONTACT_SPEED, contact_speed_mps),
    RANGED(FF_SET_CONTACT_RELEASE_SPEED, contact_release_speed_mps),
    RANGED(FF_SET_CAPSULE_RADIUS, capsule_radius_m),
    RANGED(FF_SET_STEP_LOOK_AHEAD, step_look_ahead_s),
    RANGED(FF_SET_PLANTED_MAX_SPEED, planted_max_speed_mps),
};

static ff_session* session;
static ff_frame_header header;
static ff_character_pose characters[2];
static ff_foot_pose feet[4];
static ff_correction_info answer;
static ff_character_correction out_characters[2];
static ff_foot_correction out_feet[4];

static void Reset(void) {
  int i;
  memset(characters, 0, sizeof characters);
  memset(feet, 0, sizeof feet);
  for (i = 0; i < 2; ++i) {
    characters[i].character_id = (uint64_t)(i + 1);
    characters[i].root_position.x = 3.0f * (float)i;
    characters[i].root_rotation.w = 1.0f;
    characters[i].foot_count = 2;
  }
  for (i = 0; i < 4; ++i) {
    feet[i].ankle_position.x = 3.0f * (float)(i / 2) + (i % 2 == 0 ? -0.1f : 0.1f);
    feet[i].ankle_position.y = 0.1f;
    feet[i].ankle_rotation.w = 1.0f;
    feet[i].contact_weight = 1.0f;
    feet[i].has_contact_weight = 1;
  }
  memset(&header, 0, sizeof header);
}

/* One frame with `settings` (NULL: none) through ff_session_correct. */
static ff_status Correct(const ff_solver_settings* settings) {
  header.settings = settings;
  header.time_s += 1.0 / 60.0;
  return ff_session_correct(session, &header, characters, 2, feet, 4, 5000, &answer, out_characters,
                            2, out_feet, 4);
}

int main(int argc, char** argv) {
  ff_client* client = NULL;
  ff_session_options options;
  ff_solver_settings settings;
  ff_status status;
  char error[256];
  size_t i;
  unsigned int covered = 0;
  const float floor_positions[] = {-20, 0, -20, 20, 0, -20, 20, 0, 20, -20, 0, 20};
  const uint32_t floor_indices[] = {0, 2, 1, 0, 3, 2};

  CHECK(argc == 2, "usage: footfall_c_abi_settings HOST:PORT");
  CHECK(ff_abi_version() == 2 && FF_ABI_VERSION == 2, "abi version 2");
  status = ff_client_connect(argv[1], NULL, &client, error, sizeof error);
  if (status != FF_OK) fprintf(stderr, "connect: %s\n", error);
  CHECK(status == FF_OK, "connect");
  CHECK(ff_client_upload_mesh(client, "floor", FF_FRAME_UNITY, floor_positions, 12, floor_indices,
                              6, 0, NULL) == FF_OK,
        "upload");
  /* Sticky for the stream: no smoothing and no lock, so that every answer shows its frame's
   * settings at once (both are stream state). */
  memset(&settings, 0, sizeof settings);
  settings.set_fields = FF_SET_SMOOTHING | FF_SET_FOOT_LOCK;
  ff_session_options_init(&options);
  options.level_id = "floor";
  options.frame = FF_FRAME_UNITY;
  options.settings = &settings;
  CHECK(ff_session_open(client, &options, &session) == FF_OK, "open");
  Reset();
  CHECK(Correct(NULL) == FF_OK && answer.character_count == 2, "a plain frame");
  CHECK(fabsf(out_feet[0].ik_position.y - 0.08f) < 0.01f, "default foot height");

  /* Every ranged setting, alone and out of range: refused, naming that field. */
  for (i = 0; i < sizeof kRanged / sizeof kRanged[0]; ++i) {
    char expected[96];
    memset(&settings, 0, sizeof settings);
    settings.set_fields = kRanged[i].bit;
    *(float*)((char*)&settings + kRanged[i].offset) = -1.0f;
    status = Correct(&settings);
    snprintf(expected, sizeof expected, "settings.%s is -1", kRanged[i].name);
    if (status != FF_INVALID_ARGUMENT || !strstr(ff_session_error_message(session), expected)) {
      fprintf(stderr, "%s: status %s, message \"%s\", expected \"%s\"\n", kRanged[i].name,
              ff_status_name(status), ff_session_error_message(session), expected);
      return 1;
    }
    covered |= kRanged[i].bit;
  }
  /* Refused settings are dropped: the next plain frame is answered again. */
  CHECK(Correct(NULL) == FF_OK, "answered after refusals");

  memset(&settings, 0, sizeof settings);
  settings.set_fields = FF_SET_PROBE_COUNT;
  settings.probe_count = 4;
  CHECK(Correct(&settings) == FF_INVALID_ARGUMENT &&
            strstr(ff_session_error_message(session), "probe_count is 4"),
        "probe_count reaches the server");
  covered |= FF_SET_PROBE_COUNT;
  /* An algorithm outside the enum is refused before it is sent. */
  settings.set_fields = FF_SET_ALGORITHM;
  settings.algorithm = 9;
  CHECK(Correct(&settings) == FF_INVALID_ARGUMENT &&
            strstr(ff_session_error_message(session), "settings.algorithm is 9"),
        "unknown algorithm");
  /* The algorithm by its effect: a toe base at the ankle's height (heel raised) keeps the
   * ankle up with the toes algorithm (its ray is under the toes); the ankle one puts the ankle
   * at foot_height_m above the floor. */
  for (i = 0; i < 4; ++i) {
    feet[i].toe_position = feet[i].ankle_position;
    feet[i].toe_position.z += 0.12f;
    feet[i].has_toe_position = 1;
  }
  settings.algorithm = 1;
  CHECK(Correct(&settings) == FF_OK && fabsf(out_feet[0].ik_position.y - 0.08f) < 0.01f,
        "ankle algorithm");
  settings.algorithm = 2;
  CHECK(Correct(&settings) == FF_OK && fabsf(out_feet[0].ik_position.y - 0.08f) > 0.02f,
        "toes algorithm");
  for (i = 0; i < 4; ++i) feet[i].has_toe_position = 0;
  covered |= FF_SET_ALGORITHM;

  /* Effects. A ranged one: a 20 cm ankle puts the ankle target 20 cm above the floor. */
  settings.set_fields = FF_SET_FOOT_HEIGHT;
  settings.foot_height_m = 0.2f;
  CHECK(Correct(&settings) == FF_OK && fabsf(out_feet[0].ik_position.y - 0.2f) < 0.01f,
        "foot_height_m moves the target");
  settings.foot_height_m = 0.08f;
  CHECK(Correct(&settings) == FF_OK && fabsf(out_feet[0].ik_position.y - 0.08f) < 0.01f,
        "foot_height_m back");
  /* Foot rays that see no layer find no ground: weight 0. */
  settings.set_fields = FF_SET_IK_LAYER_MASK;
  settings.ik_layer_mask = 0;
  CHECK(Correct(&settings) == FF_OK && !out_feet[0].grounded && out_feet[0].position_weight == 0,
        "ik_layer_mask hides the floor from the feet");
  covered |= FF_SET_IK_LAYER_MASK;
  settings.ik_layer_mask = 0xFFFFFFFFu;
  CHECK(Correct(&settings) == FF_OK && out_feet[0].grounded, "ik_layer_mask back");
  /* A body probe that sees no layer: the character is not grounded, its feet still are. */
  settings.set_fields = FF_SET_BODY_LAYER_MASK;
  settings.body_layer_mask = 0;
  CHECK(Correct(&settings) == FF_OK && !out_characters[0].grounded && out_feet[0].grounded,
        "body_layer_mask hides the floor from the body");
  covered |= FF_SET_BODY_LAYER_MASK;
  settings.body_layer_mask = 0xFFFFFFFFu;
  CHECK(Correct(&settings) == FF_OK && out_characters[0].grounded, "body_layer_mask back");
  /* Foot lock: a planted foot held still is pinned within a few frames, and never without it. */
  settings.set_fields = FF_SET_FOOT_LOCK | FF_SET_PELVIS | FF_SET_PLANT_PREDICTION;
  settings.foot_lock = 1;
  settings.pelvis = 1;
  settings.plant_prediction = 1;
  for (i = 0; i < 10 && !out_feet[0].locked; ++i) CHECK(Correct(&settings) == FF_OK, "lock on");
  CHECK(out_feet[0].locked, "foot_lock pins a planted foot");
  settings.foot_lock = 0;
  for (i = 0; i < 10; ++i) CHECK(Correct(&settings) == FF_OK && !out_feet[0].locked, "lock off");
  covered |= FF_SET_FOOT_LOCK | FF_SET_PELVIS | FF_SET_PLANT_PREDICTION;
  /* Per foot: the leg length and hip reach the server (each its own character's error). */
  feet[3].leg_length_m = 5.0f;
  feet[3].has_leg_length = 1;
  CHECK(Correct(NULL) == FF_OK && !out_characters[0].has_error && out_characters[1].has_error,
        "leg length out of range");
  CHECK(ff_session_character_error(session, 1, error, sizeof error) > 0 &&
            strstr(error, "feet[1].leg_length_m is 5"),
        "leg length error names the field");
  feet[3].has_leg_length = 0;
  feet[2].hip_position.y = (float)NAN;
  feet[2].has_hip_position = 1;
  CHECK(Correct(NULL) == FF_OK && out_characters[1].has_error, "hip out of range");
  CHECK(ff_session_character_error(session, 1, error, sizeof error) > 0 &&
            strstr(error, "feet[0].hip_position"),
        "hip error names the field");
  feet[2].hip_position.y = 0.9f; /* a real hip and leg are accepted */
  feet[2].leg_length_m = 0.9f;
  feet[2].has_leg_length = 1;
  CHECK(Correct(NULL) == FF_OK && !out_characters[1].has_error && out_feet[2].grounded,
        "hip and leg accepted");

  /* Per character: an override reaches its character only. */
  Reset();
  memset(&settings, 0, sizeof settings);
  settings.set_fields = FF_SET_FOOT_HEIGHT;
  settings.foot_height_m = 0.2f;
  characters[1].settings = &settings;
  CHECK(Correct(NULL) == FF_OK, "override frame");
  CHECK(fabsf(out_feet[0].ik_position.y - 0.08f) < 0.01f, "no override: default height");
  CHECK(fabsf(out_feet[2].ik_position.y - 0.2f) < 0.01f, "override: its height");
  settings.foot_height_m = 7.0f;
  CHECK(Correct(NULL) == FF_OK && !out_characters[0].has_error && out_characters[1].has_error,
        "bad override");
  CHECK(ff_session_character_error(session, 1, error, sizeof error) > 0 &&
            strstr(error, "settings.foot_height_m is 7"),
        "override error names the field");
  settings.set_fields = FF_SET_ALGORITHM;
  settings.algorithm = 5;
  CHECK(Correct(NULL) == FF_INVALID_ARGUMENT &&
            strstr(ff_session_error_message(session), "characters[1].settings.algorithm is 5"),
        "an override's unknown algorithm is refused before it is sent");

  /* Accepted: every field at once, at its default but smoothing and lock still off (the
   * override gone). */
  characters[1].settings = NULL;
  memset(&settings, 0, sizeof settings);
  settings.set_fields = FF_SET_ALL;
  settings.algorithm = 2;
  settings.foot_height_m = 0.08f;
  settings.toe_height_m = 0.03f;
  settings.ray_start_above_m = 0.5f;
  settings.ray_length_below_m = 0.6f;
  settings.ik_layer_mask = settings.body_layer_mask = 0xFFFFFFFFu;
  settings.pelvis = settings.plant_prediction = 1;
  settings.probe_count = 5;
  settings.max_foot_angle_deg = 45.0f;
  settings.lock_release_distance_m = 0.15f;
  settings.pelvis_max_offset_m = 0.35f;
  settings.leg_length_m = 0.95f;
  settings.probe_heel_offset_m = 0.05f;
  settings.probe_ball_offset_m = 0.13f;
  settings.probe_side_offset_m = 0.045f;
  settings.lock_blend_time_s = 0.15f;
  settings.pelvis_max_speed_mps = 1.5f;
  settings.step_min_height_m = 0.05f;
  settings.step_max_height_m = 0.45f;
  settings.contact_height_m = 0.03f;
  settings.contact_release_height_m = 0.05f;
  settings.contact_speed_mps = 0.2f;
  settings.contact_release_speed_mps = 0.4f;
  settings.capsule_radius_m = 0.3f;
  settings.step_look_ahead_s = 0.25f;
  settings.planted_max_speed_mps = 1.0f;
  status = Correct(&settings);
  if (status != FF_OK) fprintf(stderr, "defaults: %s\n", ff_session_error_message(session));
  CHECK(status == FF_OK && fabsf(out_feet[0].ik_position.y - 0.08f) < 0.01f, "all defaults");
  CHECK(fabsf(out_feet[2].ik_position.y - 0.08f) < 0.01f, "all defaults: no override left");
  CHECK(covered == FF_SET_ALL, "every FF_SET_* bit covered");

  ff_session_close(session);
  ff_client_close(client);
  printf("c_abi_settings: ok (%zu ranged settings refused by name, every FF_SET_* bit covered)\n",
         sizeof kRanged / sizeof kRanged[0]);
  return 0;
}

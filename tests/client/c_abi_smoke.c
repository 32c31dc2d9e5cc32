/* A C99 program on the footfall C ABI alone, as an engine binding uses it: connect, upload a
 * floor in Unity's frame, list and raycast, open a session, correct a frame with a bad
 * character (its own error, the rest answered), stream frames and read the newest answer.
 * Usage: footfall_c_abi_smoke HOST:PORT [CA.pem CLIENT.pem CLIENT.key TOKEN]: with the four
 * more arguments it connects over mutual TLS with a bearer token (ff_client_connect_secure), after
 * showing that the same connection without the token is refused with FF_UNAUTHENTICATED.
 * Prints "c_abi_smoke: ok" and exits 0 on success. */
#define _POSIX_C_SOURCE 199309L /* nanosleep */

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "footfall/footfall.h"

#define CHECK(condition, what)                                               \
  do {                                                                       \
    if (!(condition)) {                                                      \
      fprintf(stderr, "c_abi_smoke: %s failed (line %d)\n", what, __LINE__); \
      return 1;                                                              \
    }                                                                        \
  } while (0)

static ff_character_pose Character(uint64_t id, float x, float z) {
  ff_character_pose c;
  memset(&c, 0, sizeof c);
  c.character_id = id;
  c.root_position.x = x;
  c.root_position.z = z;
  c.root_rotation.w = 1.0f; /* Unity: facing +Z */
  c.foot_count = 2;
  return c;
}

static ff_foot_pose Foot(float x, float z) {
  ff_foot_pose f;
  memset(&f, 0, sizeof f);
  f.ankle_position.x = x;
  f.ankle_position.y = 0.1f; /* 2 cm above where the ankle should be: the solver lowers it */
  f.ankle_position.z = z;
  f.ankle_rotation.w = 1.0f;
  f.contact_weight = 1.0f;
  f.has_contact_weight = 1;
  return f;
}

/* The whole file into `buffer` (NUL-terminated); 0 when it cannot be read or does not fit. */
static int ReadFile(const char* path, char* buffer, size_t size) {
  FILE* file = fopen(path, "rb");
  size_t n;
  if (!file) return 0;
  n = fread(buffer, 1, size - 1, file);
  fclose(file);
  if (n == 0 || n == size - 1) return 0;
  buffer[n] = '\0';
  return 1;
}

static char ca_pem[16384], cert_pem[16384], key_pem[16384];

int main(int argc, char** argv) {
  ff_client* client = NULL;
  ff_session* session = NULL;
  ff_session_options options;
  ff_level_info info;
  ff_level_info levels[8];
  size_t level_count = 0;
  ff_ray ray;
  ff_ray_hit hit;
  ff_character_pose characters[2];
  ff_foot_pose feet[4];
  ff_frame_header header;
  ff_correction_info answer;
  ff_character_correction out_characters[2];
  ff_foot_correction out_feet[4];
  ff_session_stats stats;
  char error[256];
  ff_status status;
  uint64_t frame_id = 0;
  int i;
  /* A 40 m floor at y = 0 in Unity coordinates (two triangles). */
  const float floor_positions[] = {-20, 0, -20, 20, 0, -20, 20, 0, 20, -20, 0, 20};
  const uint32_t floor_indices[] = {0, 2, 1, 0, 3, 2};

  ff_client_security security;
  const ff_client_security* secure = NULL;
  CHECK(argc == 2 || argc == 6,
        "usage: footfall_c_abi_smoke HOST:PORT [CA.pem CLIENT.pem CLIENT.key TOKEN]");
  if (argc == 6) {
    CHECK(ReadFile(argv[2], ca_pem, sizeof ca_pem), "read the CA");
    CHECK(ReadFile(argv[3], cert_pem, sizeof cert_pem), "read the client certificate");
    CHECK(ReadFile(argv[4], key_pem, sizeof key_pem), "read the client key");
    ff_client_security_init(&security);
    CHECK(security.tls == 0 && security.auth_token == NULL, "security defaults");
    security.tls_root_certs_pem = ca_pem;
    security.tls_client_cert_pem = cert_pem;
    security.tls_client_key_pem = key_pem;
    /* Mutual TLS without the token: connected, and every call refused as unauthenticated. */
    status = ff_client_connect_secure(argv[1], NULL, &security, &client, error, sizeof error);
    if (status != FF_OK) fprintf(stderr, "connect without token: %s\n", error);
    CHECK(status == FF_OK, "connect without token");
    CHECK(ff_client_list_levels(client, levels, 8, &level_count) == FF_UNAUTHENTICATED,
          "a call without the token is unauthenticated");
    ff_client_close(client);
    client = NULL;
    /* A client certificate without its key is refused before anything is sent. */
    security.tls_client_key_pem = NULL;
    CHECK(ff_client_connect_secure(argv[1], NULL, &security, &client, error, sizeof error) ==
                  FF_INVALID_ARGUMENT &&
              client == NULL,
          "certificate without key");
    security.tls_client_key_pem = key_pem;
    security.auth_token = argv[5];
    secure = &security;
  }
  CHECK(ff_abi_version() == FF_ABI_VERSION, "abi version");
  CHECK(strcmp(ff_status_name(FF_NOT_FOUND), "NOT_FOUND") == 0, "status name");

  /* No server there: a status and a message, no handle. */
  {
    ff_client_options quick;
    ff_client* none = (ff_client*)1;
    ff_client_options_init(&quick);
    quick.connect_timeout_ms = 200;
    status = ff_client_connect("127.0.0.1:1", &quick, &none, error, sizeof error);
    CHECK(status == FF_UNAVAILABLE && none == NULL && strlen(error) > 0, "connect to nothing");
  }

  status = ff_client_connect_secure(argv[1], NULL, secure, &client, error, sizeof error);
  if (status != FF_OK) fprintf(stderr, "connect: %s\n", error);
  CHECK(status == FF_OK && client != NULL, "connect");

  status = ff_client_upload_mesh(client, "floor", FF_FRAME_UNITY, floor_positions, 12,
                                 floor_indices, 6, 0, &info);
  if (status != FF_OK) fprintf(stderr, "upload: %s\n", ff_client_error_message(client));
  CHECK(status == FF_OK && info.triangle_count == 2 && info.version == 1, "upload");
  CHECK(ff_client_list_levels(client, levels, 8, &level_count) == FF_OK && level_count == 2,
        "list levels");
  CHECK(ff_client_load_level(client, "x", "missing.obj", NULL) != FF_OK &&
            strstr(ff_client_error_message(client), "missing.obj") != NULL,
        "load error message");

  memset(&ray, 0, sizeof ray);
  ray.origin.x = 1;
  ray.origin.y = 3;
  ray.origin.z = 2;
  ray.direction.y = -1;
  ray.layer_mask = 0xFFFFFFFFu;
  CHECK(ff_client_raycast(client, "floor", FF_FRAME_UNITY, &ray, 1, &hit) == FF_OK, "raycast");
  CHECK(hit.hit && fabsf(hit.distance - 3.0f) < 1e-3f && fabsf(hit.point.x - 1.0f) < 1e-4f,
        "raycast hit");

  ff_session_options_init(&options);
  options.level_id = "floor";
  options.frame = FF_FRAME_UNITY;
  CHECK(ff_session_open(client, &options, &session) == FF_OK && session != NULL, "open");

  /* Correct: character 2 has a NaN ankle; it gets its own error, character 1 is answered. */
  characters[0] = Character(1, 0.0f, 0.0f);
  characters[1] = Character(2, 3.0f, 0.0f);
  feet[0] = Foot(-0.1f, 0.0f);
  feet[1] = Foot(0.1f, 0.0f);
  feet[2] = Foot(2.9f, 0.0f);
  feet[3] = Foot(3.1f, 0.0f);
  feet[2].ankle_position.y = (float)NAN;
  memset(&header, 0, sizeof header);
  status = ff_session_correct(session, &header, characters, 2, feet, 4, 5000, &answer,
                              out_characters, 2, out_feet, 4);
  if (status != FF_OK) fprintf(stderr, "correct: %s\n", ff_session_error_message(session));
  CHECK(status == FF_OK, "correct");
  CHECK(answer.available && answer.character_count == 2 && answer.frame_error == FF_OK,
        "correct answer");
  CHECK(!out_characters[0].has_error && out_characters[0].foot_count == 2, "good character");
  CHECK(out_feet[0].grounded && out_feet[0].position_weight > 0.5f, "grounded foot");
  CHECK(fabsf(out_feet[0].ik_position.y - 0.08f) < 0.02f, "foot on the floor");
  CHECK(fabsf(out_feet[0].ik_position.x + 0.1f) < 0.02f, "foot where it was (Unity x)");
  CHECK(out_characters[1].has_error && out_characters[1].foot_count == 0, "bad character");
  CHECK(ff_session_character_error(session, 1, error, sizeof error) > 0 &&
            strstr(error, "NaN") != NULL,
        "character error message");

  /* The engine loop: submit frames, read the newest answer (never blocks). */
  feet[2].ankle_position.y = 0.1f;
  for (i = 0; i < 500; ++i) {
    header.time_s = i / 60.0;
    CHECK(ff_session_submit(session, &header, characters, 2, feet, 4, &frame_id) == FF_OK,
          "submit");
    CHECK(ff_session_latest(session, &answer, out_characters, 2, out_feet, 4) == FF_OK, "latest");
    if (answer.available && answer.frame_id == frame_id) break;
    {
      struct timespec pause = {0, 10 * 1000 * 1000};
      nanosleep(&pause, NULL);
    }
  }
  CHECK(answer.available && answer.frame_id == frame_id, "a streamed frame answered");
  CHECK(answer.weight_scale == 1.0f && answer.connected, "live answer");
  CHECK(answer.character_count == 2 && !out_characters[1].has_error, "both answered");
  CHECK(out_feet[2].grounded, "second character grounded");

  /* Foot counts that do not add up are refused on the spot. */
  CHECK(ff_session_submit(session, &header, characters, 2, feet, 3, NULL) == FF_INVALID_ARGUMENT,
        "foot count check");

  CHECK(ff_session_get_stats(session, &stats) == FF_OK, "stats");
  CHECK(stats.frames_answered >= 2 && stats.frames_submitted >= stats.frames_answered, "stats");

  /* Moving ground: a lift (part 1) uploaded in Unity's frame, raised to 1 m and rising 0.5 m/s;
   * the feet on it answer its part id and its velocity. */
  {
    const uint32_t lift_part = 1;
    ff_mesh lift;
    ff_part_transform at;
    ff_session* riding = NULL;
    uint32_t part_id = 0;
    ff_vec3 velocity;
    memset(&lift, 0, sizeof lift);
    lift.name = "lift";
    lift.positions = floor_positions;
    lift.position_float_count = 12;
    lift.indices = floor_indices;
    lift.index_count = 6;
    status =
        ff_client_upload_part_meshes(client, "lift", FF_FRAME_UNITY, &lift, &lift_part, 1, &info);
    if (status != FF_OK) fprintf(stderr, "upload lift: %s\n", ff_client_error_message(client));
    CHECK(status == FF_OK, "upload part meshes");
    options.level_id = "lift";
    CHECK(ff_session_open(client, &options, &riding) == FF_OK, "open on the lift");
    memset(&at, 0, sizeof at);
    at.part_id = 1;
    at.position.y = 1.0f;
    at.rotation.w = 1.0f;
    at.has_velocity = 1;
    at.velocity.y = 0.5f;
    CHECK(ff_session_set_parts(riding, &at, 1) == FF_OK, "set parts");
    feet[0].ankle_position.y = feet[1].ankle_position.y = 1.1f;
    memset(&header, 0, sizeof header);
    status = ff_session_correct(riding, &header, characters, 1, feet, 2, 5000, &answer,
                                out_characters, 1, out_feet, 2);
    if (status != FF_OK) fprintf(stderr, "correct lift: %s\n", ff_session_error_message(riding));
    CHECK(status == FF_OK && out_feet[0].grounded, "correct on the lift");
    CHECK(fabsf(out_feet[0].ground_point.y - 1.0f) < 1e-3f, "the lift where it was put");
    CHECK(ff_session_ground_motion(riding, 0, &part_id, &velocity) == FF_OK && part_id == 1,
          "ground motion: the part");
    CHECK(fabsf(velocity.y - 0.5f) < 1e-4f && fabsf(velocity.x) < 1e-4f, "ground velocity");
    CHECK(ff_session_ground_motion(riding, 2, &part_id, &velocity) == FF_OUT_OF_RANGE,
          "ground motion past the feet");
    ff_session_close(riding);
  }

  ff_session_close(session);
  ff_client_close(client);
  printf("c_abi_smoke: ok (%llu frames answered, rtt p50 %.2f ms)\n",
         (unsigned long long)stats.frames_answered, stats.rtt_p50_ms);
  return 0;
}

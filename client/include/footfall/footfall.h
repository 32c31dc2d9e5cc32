/* footfall C ABI: what Unity (P/Invoke), Unreal and Godot (GDExtension) bind. C99, no C++ type
 * and no exception crosses it; every struct is plain data with a fixed layout (blittable: ints,
 * floats, doubles, pointers), so it maps 1:1 onto C# [StructLayout(Sequential)] structs.
 *
 *   ff_client* client = NULL;
 *   char error[256];
 *   if (ff_client_connect("127.0.0.1:50051", NULL, &client, error, sizeof error) != FF_OK) ...
 *   (over TLS with a token: ff_client_security_init(&security); security.tls_root_certs_pem =
 *    ca_pem; security.auth_token = token; ff_client_connect_secure(address, NULL, &security, ...))
 *   ff_session_options options;
 *   ff_session_options_init(&options);
 *   options.level_id = "demo";
 *   options.frame = FF_FRAME_UNITY;
 *   ff_session* session = NULL;
 *   ff_session_open(client, &options, &session);
 *   every frame:
 *     ff_session_submit(session, &header, characters, n, feet, foot_count, NULL);
 *     ff_session_latest(session, &info, out_characters, n, out_feet, foot_count);
 *   ff_session_close(session);
 *   ff_client_close(client);
 *
 * Conventions: see footfall/engine_frame.h and footfall/types.h (the C++ API these functions
 * wrap; field meanings and units are the same). Positions and rotations are in the session's
 * frame (ff_session_options.frame); the client functions take a frame where they take geometry.
 * Booleans are int (0 false, non-zero true).
 *
 * Ownership: handles are created by ff_*_connect / ff_session_open and freed by ff_*_close;
 * every pointer argument is borrowed for the duration of the call only (nothing is retained);
 * output arrays are provided by the caller with their capacity.
 * Errors: functions return ff_status (FF_OK = 0, else a gRPC status code); the message of the
 * last failed call on a handle is ff_client_error_message / ff_session_error_message, valid until
 * the next call on that handle from any thread.
 * Threads: a client may be used from any thread; a session's submit and latest may be called
 * from the game thread while its stream runs in the background (see footfall/session.h), but
 * the error message of a handle is shared by its threads. Never close a handle while another
 * thread is using it. Submit and latest never block; every other call has a deadline. */
#ifndef FOOTFALL_FOOTFALL_H_
#define FOOTFALL_FOOTFALL_H_

#include <stddef.h>
#include <stdint.h>

#include "footfall/export.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Bumped when a struct layout or a signature changes. A binding compares ff_abi_version() with
 * the version it was written for and refuses to run on any other.
 *   1: the first C ABI.
 *   2: ff_solver_settings carries every solver setting (FF_SET_PROBE_HEEL_OFFSET ...
 *      FF_SET_PLANTED_MAX_SPEED appended), ff_foot_pose the animated hip and leg length,
 *      ff_character_pose a per-character settings override; ff_client_upload_meshes. */
#define FF_ABI_VERSION 2
FOOTFALL_API int ff_abi_version(void);

/* The gRPC status codes, by value. */
typedef enum ff_status {
  FF_OK = 0,
  FF_CANCELLED = 1,
  FF_UNKNOWN = 2,
  FF_INVALID_ARGUMENT = 3,
  FF_DEADLINE_EXCEEDED = 4,
  FF_NOT_FOUND = 5,
  FF_ALREADY_EXISTS = 6,
  FF_PERMISSION_DENIED = 7,
  FF_RESOURCE_EXHAUSTED = 8,
  FF_FAILED_PRECONDITION = 9,
  FF_ABORTED = 10,
  FF_OUT_OF_RANGE = 11,
  FF_UNIMPLEMENTED = 12,
  FF_INTERNAL = 13,
  FF_UNAVAILABLE = 14,
  FF_DATA_LOSS = 15,
  FF_UNAUTHENTICATED = 16
} ff_status;

/* "OK", "NOT_FOUND", ... Static storage: never free it. */
FOOTFALL_API const char* ff_status_name(ff_status status);

/* See footfall/engine_frame.h for the exact mappings. */
typedef enum ff_engine_frame {
  FF_FRAME_CANONICAL = 0, /* glTF, Godot: right-handed, +Y up, meters */
  FF_FRAME_UNITY = 1,     /* left-handed, +Y up, +Z forward, meters */
  FF_FRAME_UNREAL = 2     /* left-handed, +Z up, +X forward, centimeters */
} ff_engine_frame;

typedef struct ff_vec3 {
  float x, y, z;
} ff_vec3;

typedef struct ff_quat {
  float x, y, z, w; /* unit, Hamilton; identity = (0, 0, 0, 1) */
} ff_quat;

/* Conversions between an engine frame and the canonical frame (pure, thread-safe). */
FOOTFALL_API ff_vec3 ff_position_to_canonical(ff_engine_frame frame, ff_vec3 position);
FOOTFALL_API ff_vec3 ff_position_from_canonical(ff_engine_frame frame, ff_vec3 position_m);
FOOTFALL_API ff_vec3 ff_direction_to_canonical(ff_engine_frame frame, ff_vec3 direction);
FOOTFALL_API ff_vec3 ff_direction_from_canonical(ff_engine_frame frame, ff_vec3 direction);
FOOTFALL_API ff_quat ff_orientation_to_canonical(ff_engine_frame frame, ff_quat orientation);
FOOTFALL_API ff_quat ff_orientation_from_canonical(ff_engine_frame frame, ff_quat orientation);

/* ---- Client ----------------------------------------------------------------------------- */

typedef struct ff_client ff_client;

typedef struct ff_client_options {
  int32_t connect_timeout_ms; /* wait this long for the server; 0 = do not wait. Default 2000 */
  int require_connection;     /* fail with FF_UNAVAILABLE when not reachable. Default 1 */
  int32_t call_timeout_ms;    /* list, unload, raycast. Default 5000 */
  int32_t level_timeout_ms;   /* load, upload. Default 60000 */
  int32_t reconnect_min_ms;   /* channel connection backoff. Default 100 */
  int32_t reconnect_max_ms;   /* Default 2000 */
} ff_client_options;

/* Fills the defaults. */
FOOTFALL_API void ff_client_options_init(ff_client_options* options);

/* Connects to "host:port" or "unix:/path". `options` may be NULL (defaults). On success *out is
 * a new handle (free it with ff_client_close); on failure *out is NULL and, when `error` is not
 * NULL, the message is written there (NUL-terminated, truncated to error_size). */
FOOTFALL_API ff_status ff_client_connect(const char* address, const ff_client_options* options,
                                         ff_client** out, char* error, size_t error_size);
/* Transport security and token of a connection (footfall::ClientOptions has the same fields).
 * Strings are NUL-terminated PEM text or token, not file paths; NULL or "" = not given. */
typedef struct ff_client_security {
  int tls;                         /* non-zero: TLS even when no PEM is given. Default 0 */
  const char* tls_root_certs_pem;  /* verify the server with these roots; NULL = gRPC's */
  const char* tls_client_cert_pem; /* present this certificate chain (mutual TLS) ... */
  const char* tls_client_key_pem;  /* ... with this private key: both or neither */
  const char* tls_server_name;     /* the name the server's certificate carries; NULL = host */
  const char* auth_token;          /* sent as "authorization: Bearer TOKEN" on every call */
} ff_client_security;

/* Fills the defaults (plaintext, no token). */
FOOTFALL_API void ff_client_security_init(ff_client_security* security);

/* ff_client_connect with transport security and a token; `security` may be NULL (the same as
 * ff_client_connect). TLS is used when security->tls is non-zero or any PEM is given.
 * FF_INVALID_ARGUMENT for a certificate without its key (or the reverse) or a token with a
 * character outside visible ASCII. Calls the server refuses for their token fail with
 * FF_UNAUTHENTICATED (no or unknown token) or FF_PERMISSION_DENIED (read-only token). */
FOOTFALL_API ff_status ff_client_connect_secure(const char* address,
                                                const ff_client_options* options,
                                                const ff_client_security* security, ff_client** out,
                                                char* error, size_t error_size);
/* Frees the handle. Sessions opened from it stay valid (they hold their own channel). NULL ok. */
FOOTFALL_API void ff_client_close(ff_client* client);
/* Message of the last failed call on this client; "" after a success. Owned by the handle. */
FOOTFALL_API const char* ff_client_error_message(const ff_client* client);

typedef struct ff_level_info {
  char level_id[128]; /* NUL-terminated (truncated beyond 127 bytes) */
  uint64_t version;
  uint64_t triangle_count;
  uint64_t vertex_count;
  ff_vec3 bounds_min; /* canonical, meters */
  ff_vec3 bounds_max;
  uint64_t memory_bytes;
  double build_ms;
} ff_level_info;

/* Loads `path` (relative to the server's asset root) as `level_id`. `info` may be NULL. */
FOOTFALL_API ff_status ff_client_load_level(ff_client* client, const char* level_id,
                                            const char* path, ff_level_info* info);
/* Uploads one triangle mesh as `level_id` (replacing any level of that id): `positions` holds
 * 3 floats per vertex in `frame`, `indices` 3 per triangle; `layer` 0..31. `info` may be NULL. */
FOOTFALL_API ff_status ff_client_upload_mesh(ff_client* client, const char* level_id,
                                             ff_engine_frame frame, const float* positions,
                                             size_t position_float_count, const uint32_t* indices,
                                             size_t index_count, uint32_t layer,
                                             ff_level_info* info);
/* One named piece of a level for ff_client_upload_meshes (ABI 2). */
typedef struct ff_mesh {
  const char* name;       /* NULL or "": "mesh<index>" */
  const float* positions; /* 3 floats per vertex, in the call's frame */
  size_t position_float_count;
  const uint32_t* indices; /* 3 per triangle, into this mesh's vertices */
  size_t index_count;
  uint32_t layer; /* 0..31 */
} ff_mesh;

/* Uploads `count` meshes as one level `level_id` (replacing any level of that id), each with
 * its own layer (ABI 2): an engine's colliders on their layers, e.g. the fake stairs' steps and
 * ramp. The server's message names the mesh and index of anything malformed. */
FOOTFALL_API ff_status ff_client_upload_meshes(ff_client* client, const char* level_id,
                                               ff_engine_frame frame, const ff_mesh* meshes,
                                               size_t count, ff_level_info* info);
/* The same with movable parts (additive to ABI 2): part_ids[i] is meshes[i]'s part (0 = static;
 * a part's positions are its local frame, see ff_part_transform); NULL = all static. */
FOOTFALL_API ff_status ff_client_upload_part_meshes(ff_client* client, const char* level_id,
                                                    ff_engine_frame frame, const ff_mesh* meshes,
                                                    const uint32_t* part_ids, size_t count,
                                                    ff_level_info* info);
FOOTFALL_API ff_status ff_client_unload_level(ff_client* client, const char* level_id);
/* Writes up to `capacity` levels to `levels` and the number loaded to *count (may exceed
 * capacity: call again with more room). */
FOOTFALL_API ff_status ff_client_list_levels(ff_client* client, ff_level_info* levels,
                                             size_t capacity, size_t* count);

typedef struct ff_ray {
  ff_vec3 origin;      /* world, in the call's frame */
  ff_vec3 direction;   /* any non-zero length */
  float max_distance;  /* frame's length unit; 0 = 1000 m */
  uint32_t layer_mask; /* bit i = layer i; 0xFFFFFFFF = all */
} ff_ray;

typedef struct ff_ray_hit {
  int hit;
  float distance; /* frame's length unit */
  ff_vec3 point;
  ff_vec3 normal;
  uint32_t layer;
  uint32_t triangle_index;
} ff_ray_hit;

/* Casts `count` rays; `hits` has room for `count`. */
FOOTFALL_API ff_status ff_client_raycast(ff_client* client, const char* level_id,
                                         ff_engine_frame frame, const ff_ray* rays, size_t count,
                                         ff_ray_hit* hits);

/* ---- Session ---------------------------------------------------------------------------- */

typedef struct ff_session ff_session;

/* Settings: only the fields whose FF_SET_* bit is in `set_fields` are sent (meters, seconds,
 * degrees; never converted). See proto/footfall/v1/types.proto for ranges and defaults. */
enum {
  FF_SET_ALGORITHM = 1u << 0, /* 0 unspecified, 1 ankle, 2 toes */
  FF_SET_FOOT_HEIGHT = 1u << 1,
  FF_SET_TOE_HEIGHT = 1u << 2,
  FF_SET_RAY_START_ABOVE = 1u << 3,
  FF_SET_RAY_LENGTH_BELOW = 1u << 4,
  FF_SET_IK_LAYER_MASK = 1u << 5,
  FF_SET_FOOT_LOCK = 1u << 6,
  FF_SET_BODY_LAYER_MASK = 1u << 7,
  FF_SET_PROBE_COUNT = 1u << 8,
  FF_SET_MAX_FOOT_ANGLE = 1u << 9,
  FF_SET_SMOOTHING = 1u << 10,
  FF_SET_LOCK_RELEASE_DISTANCE = 1u << 11,
  FF_SET_PELVIS = 1u << 12,
  FF_SET_PELVIS_MAX_OFFSET = 1u << 13,
  FF_SET_PLANT_PREDICTION = 1u << 14,
  FF_SET_LEG_LENGTH = 1u << 15,
  /* ABI 2 */
  FF_SET_PROBE_HEEL_OFFSET = 1u << 16,
  FF_SET_PROBE_BALL_OFFSET = 1u << 17,
  FF_SET_PROBE_SIDE_OFFSET = 1u << 18,
  FF_SET_LOCK_BLEND_TIME = 1u << 19,
  FF_SET_PELVIS_MAX_SPEED = 1u << 20,
  FF_SET_STEP_MIN_HEIGHT = 1u << 21,
  FF_SET_STEP_MAX_HEIGHT = 1u << 22,
  FF_SET_CONTACT_HEIGHT = 1u << 23,
  FF_SET_CONTACT_RELEASE_HEIGHT = 1u << 24,
  FF_SET_CONTACT_SPEED = 1u << 25,
  FF_SET_CONTACT_RELEASE_SPEED = 1u << 26,
  FF_SET_CAPSULE_RADIUS = 1u << 27,
  FF_SET_STEP_LOOK_AHEAD = 1u << 28,
  FF_SET_PLANTED_MAX_SPEED = 1u << 29,
  FF_SET_ALL = (1u << 30) - 1u /* every setting above */
};

/* Every field of footfall.v1.SolverSettings (the ranges below are the server's; a value out of
 * range is refused with FF_INVALID_ARGUMENT and a message naming the field). */
typedef struct ff_solver_settings {
  uint32_t set_fields; /* FF_SET_* bits */
  int32_t algorithm;
  float foot_height_m;           /* [0, 0.5] ankle joint above the sole */
  float toe_height_m;            /* [0, 0.5] toe-base joint above the sole */
  float ray_start_above_m;       /* (0, 5] */
  float ray_length_below_m;      /* (0, 5] */
  uint32_t ik_layer_mask;        /* bit i = layer i: layers the foot rays see */
  int foot_lock;                 /* pin planted feet (stream only) */
  uint32_t body_layer_mask;      /* layers the root / body probe sees */
  uint32_t probe_count;          /* rays per foot: 1, 3 or 5 */
  float max_foot_angle_deg;      /* [0, 89] */
  float smoothing_hz;            /* [0, 1000], 0 = off */
  float lock_release_distance_m; /* (0, 2] */
  int pelvis;
  float pelvis_max_offset_m; /* [0, 1] */
  int plant_prediction;
  float leg_length_m; /* (0, 3] hip to sole, fully stretched */
  /* ABI 2 */
  float probe_heel_offset_m;       /* [0, 0.5] heel ray behind the ankle */
  float probe_ball_offset_m;       /* [0, 0.5] ball ray ahead of the ankle */
  float probe_side_offset_m;       /* [0, 0.5] side rays to each side */
  float lock_blend_time_s;         /* [0, 2] released pin back to the live target */
  float pelvis_max_speed_mps;      /* (0, 20] */
  float step_min_height_m;         /* [0, 2] the yo-yo guard */
  float step_max_height_m;         /* (step_min_height_m, 2] */
  float contact_height_m;          /* [0, 1] derived contact: full up to this sole height */
  float contact_release_height_m;  /* (contact_height_m, 2] none from this one on */
  float contact_speed_mps;         /* [0, 20] full up to this sole speed */
  float contact_release_speed_mps; /* (contact_speed_mps, 50] none from this one on */
  float capsule_radius_m;          /* (0, 2] root probe footprint */
  float step_look_ahead_s;         /* [0, 2] seconds of travel */
  float planted_max_speed_mps;     /* (0, 20] planted target's glide on stairs */
} ff_solver_settings;

typedef struct ff_session_options {
  const char* level_id;               /* level of every frame whose header names none; copied */
  ff_engine_frame frame;              /* frame of poses in and corrections out. Default canonical */
  const ff_solver_settings* settings; /* sticky settings for every stream; NULL = none; copied */
  uint32_t packed_min_characters;     /* default 64; 0 = never packed */
  int32_t fade_time_ms;               /* default 300 */
  int32_t stale_after_ms;             /* default 250 */
  int32_t reconnect_min_ms;           /* default 100 */
  int32_t reconnect_max_ms;           /* default 2000 */
  int32_t stall_timeout_ms;           /* default 3000; 0 = never */
} ff_session_options;

FOOTFALL_API void ff_session_options_init(ff_session_options* options);

/* Opens a StreamCorrections session (never waits for the server). `options` may be NULL.
 * Free with ff_session_close. */
FOOTFALL_API ff_status ff_session_open(ff_client* client, const ff_session_options* options,
                                       ff_session** out);
/* Cancels the stream and frees the handle (waits for gRPC to confirm the cancellation, not
 * for the server). NULL ok. */
FOOTFALL_API void ff_session_close(ff_session* session);
FOOTFALL_API const char* ff_session_error_message(const ff_session* session);

typedef struct ff_foot_pose {
  ff_vec3 ankle_position;
  ff_quat ankle_rotation;
  ff_vec3 toe_position; /* read only when has_toe_position */
  int has_toe_position;
  float contact_weight; /* 0..1, read only when has_contact_weight */
  int has_contact_weight;
  /* ABI 2 */
  ff_vec3
      hip_position; /* animated hip joint (exact pelvis and reach); read when has_hip_position */
  int has_hip_position;
  float leg_length_m; /* thigh + shin, METERS in every frame (like the settings); read when
                         has_leg_length; else the settings' leg_length_m */
  int has_leg_length;
} ff_foot_pose;

/* A character; its feet are the next foot_count entries of the frame's foot array. */
typedef struct ff_character_pose {
  uint64_t character_id;
  ff_vec3 root_position;
  ff_quat root_rotation;
  ff_vec3 root_velocity; /* length unit per second */
  uint32_t foot_count;
  /* ABI 2: this character's override on top of the stream's settings, for this frame; NULL =
   * none. A frame with any override is sent in the nested form. */
  const ff_solver_settings* settings;
} ff_character_pose;

typedef struct ff_frame_header {
  const char* level_id;               /* NULL or "": the session's level */
  uint64_t frame_id;                  /* increasing; 0 = previous + 1 */
  double time_s;                      /* the engine's clock, seconds */
  const ff_solver_settings* settings; /* sticky from this frame on; NULL = none */
} ff_frame_header;

/* Hands a frame to the stream (latest wins); never blocks. `feet` holds the feet of all
 * characters in order (sum of foot_count == foot_count). The frame id used goes to *frame_id
 * when not NULL. FF_INVALID_ARGUMENT when the foot counts do not add up. */
FOOTFALL_API ff_status ff_session_submit(ff_session* session, const ff_frame_header* header,
                                         const ff_character_pose* characters,
                                         size_t character_count, const ff_foot_pose* feet,
                                         size_t foot_count, uint64_t* frame_id);

typedef struct ff_foot_correction {
  ff_vec3 ik_position;
  ff_quat ik_rotation;
  float position_weight; /* 0..1, faded while the server is away */
  float rotation_weight;
  int grounded;
  int locked;
  ff_vec3 ground_point;
  ff_vec3 ground_normal;
  uint32_t ground_layer;
  float contact_weight;
  int plant_predicted;
  ff_vec3 plant_point;
  float plant_time_s;
} ff_foot_correction;

typedef struct ff_character_correction {
  uint64_t character_id;
  ff_vec3 pelvis_offset; /* faded while the server is away */
  uint32_t first_foot;   /* index of its first foot in the output foot array */
  uint32_t foot_count;   /* 0 when has_error */
  int has_error;         /* message: ff_session_character_error */
  int grounded;          /* body probe */
  float ground_height;   /* along the frame's up axis, frame's length unit */
  float slope_deg;
} ff_character_correction;

typedef struct ff_correction_info {
  int available; /* 0: no answer yet; use the animation as it is */
  uint64_t frame_id;
  uint64_t level_version;
  double age_s;       /* seconds since the answer arrived */
  float weight_scale; /* 1 while live, fading to 0 while the server is away */
  int connected;
  size_t character_count; /* in the answer (may exceed the capacity given) */
  size_t foot_count;
  ff_status frame_error; /* FF_OK, or the whole frame's error (ff_session_error_message) */
} ff_correction_info;

/* Copies the newest answer: up to `character_capacity` characters and `foot_capacity` feet
 * (feet of characters beyond the capacity are not written). Never blocks. Also keeps the
 * answer in the handle for ff_session_character_error. Returns FF_OK even when none is
 * available yet (info->available = 0). */
FOOTFALL_API ff_status ff_session_latest(ff_session* session, ff_correction_info* info,
                                         ff_character_correction* characters,
                                         size_t character_capacity, ff_foot_correction* feet,
                                         size_t foot_capacity);

/* Sends a frame and waits for its answer at most timeout_ms, then fills the outputs like
 * ff_session_latest (unfaded). FF_DEADLINE_EXCEEDED, FF_UNAVAILABLE, or the frame's error. */
FOOTFALL_API ff_status ff_session_correct(
    ff_session* session, const ff_frame_header* header, const ff_character_pose* characters,
    size_t character_count, const ff_foot_pose* feet, size_t foot_count, int32_t timeout_ms,
    ff_correction_info* info, ff_character_correction* out_characters, size_t character_capacity,
    ff_foot_correction* out_feet, size_t foot_capacity);

/* Moving ground (additive: no struct of ABI 2 changed). Where a movable part of the level (an
 * uploaded mesh with a part id) stands, in the session's frame: the transform from the part's
 * mesh (as uploaded) to world. */
typedef struct ff_part_transform {
  uint32_t part_id; /* >= 1 */
  ff_vec3 position; /* the part's origin, world */
  ff_quat rotation; /* world rotation, local -> world */
  int has_velocity; /* 0: derived by the server from the last transform and time_s */
  ff_vec3 velocity; /* of the origin, world, length unit per second */
  int has_angular_velocity;
  ff_vec3 angular_velocity; /* world, radians per second, the frame's axes */
} ff_part_transform;

/* The parts that moved: sent with the next frame submitted (ff_session_submit or
 * ff_session_correct), once; the stream keeps each part's last transform. A later call before
 * that frame replaces the set. */
FOOTFALL_API ff_status ff_session_set_parts(ff_session* session, const ff_part_transform* parts,
                                            size_t count);

/* Of foot `foot_index` (index into the answer's feet, as in ff_session_latest): the movable part
 * it stands on (0: static ground) and the ground's velocity at its contact point, in the session's
 * frame (length unit per second): what the character controller carries. Reads the answer last
 * returned by ff_session_latest or ff_session_correct. FF_OUT_OF_RANGE past its feet. */
FOOTFALL_API ff_status ff_session_ground_motion(ff_session* session, size_t foot_index,
                                                uint32_t* part_id, ff_vec3* velocity);

/* Copies the error of character `index` of the answer last returned by ff_session_latest or
 * ff_session_correct into `buffer` (NUL-terminated, truncated); returns its full length, 0 when
 * the character has none or does not exist. */
FOOTFALL_API size_t ff_session_character_error(ff_session* session, size_t index, char* buffer,
                                               size_t size);

typedef struct ff_session_stats {
  uint64_t frames_submitted;
  uint64_t frames_sent;
  uint64_t frames_answered;
  uint64_t frames_skipped_local;
  uint64_t frames_skipped_server;
  uint64_t frames_lost;
  uint64_t frame_errors;
  uint64_t reconnects;
  int connected;
  double rtt_p50_ms;
  double rtt_p99_ms;
} ff_session_stats;

FOOTFALL_API ff_status ff_session_get_stats(ff_session* session, ff_session_stats* stats);

#ifdef __cplusplus
}
#endif

#endif /* FOOTFALL_FOOTFALL_H_ */

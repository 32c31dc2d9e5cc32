// The plain value types of the footfall client API: what an engine fills in once a frame and
// what it reads back. They mirror proto/footfall/v1/*.proto field for field (same names, same
// meaning) but carry no protobuf or gRPC type; client/src/proto_convert.cc is the one place that
// converts them.
//
// Frames and units. Unless a declaration says otherwise, every position and direction is in world
// space, in the frame of whoever holds it:
//   * through Client and a Session opened with EngineFrame::kCanonical (the default): the
//     canonical frame, right-handed, +Y up, meters, seconds (glTF's frame; a foot's forward is its
//     local +Z and its up its local +Y);
//   * through a Session opened with another EngineFrame: that engine's frame and length unit
//     (Unreal: left-handed, Z up, centimeters). Fields named `_m` then hold engine units, and
//     heights are along the engine's up axis. See engine_frame.h for the exact mappings.
// Solver settings are never converted: always meters, seconds and degrees, as in the proto.
//
// Thread-safety: plain values; no member is shared between objects.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace footfall {

// A point or a direction; its unit and frame are given by the field that holds it.
struct Vec3 {
  float x = 0.0f;
  float y = 0.0f;
  float z = 0.0f;
};

// A rotation: unit quaternion, Hamilton convention, x y z imaginary, w real. Default: identity.
struct Quat {
  float x = 0.0f;
  float y = 0.0f;
  float z = 0.0f;
  float w = 1.0f;
};

enum class Algorithm {
  kUnspecified = 0,  // server default (toes when a toe position is given, else ankle)
  kAnkle = 1,        // one ray under the ankle (seed III-B)
  kToes = 2,         // ray under the toe base, ankle reconstructed from it (seed III-C)
};

enum class SurfaceClass {
  kUnspecified = 0,  // no ground found within range
  kFlat = 1,
  kSlope = 2,
  kStairs = 3,
};

// Solver settings; every field optional: unset keeps the value from the level below (server
// defaults < a stream's sticky settings < a character's override). Ranges and defaults are those
// of proto/footfall/v1/types.proto (the server refuses out-of-range values, naming the field).
// Always meters, seconds, degrees and hertz, in any EngineFrame.
struct SolverSettings {
  std::optional<Algorithm> algorithm;
  std::optional<float> foot_height_m;       // ankle above the sole, meters [0, 0.5]
  std::optional<float> toe_height_m;        // toe base above the sole, meters [0, 0.5]
  std::optional<float> ray_start_above_m;   // meters (0, 5]
  std::optional<float> ray_length_below_m;  // meters (0, 5]
  std::optional<uint32_t> ik_layer_mask;    // bit i = layer i; layers the foot rays see
  std::optional<bool> foot_lock;            // pin planted feet (stream only)
  std::optional<uint32_t> body_layer_mask;  // layers the root / body probe sees
  std::optional<uint32_t> probe_count;      // rays per foot: 1, 3 or 5
  std::optional<float> probe_heel_offset_m;
  std::optional<float> probe_ball_offset_m;
  std::optional<float> probe_side_offset_m;
  std::optional<float> max_foot_angle_deg;       // degrees [0, 89]
  std::optional<float> smoothing_hz;             // hertz, 0 = off
  std::optional<float> lock_release_distance_m;  // meters (0, 2]
  std::optional<float> lock_blend_time_s;        // seconds [0, 2]
  std::optional<bool> pelvis;
  std::optional<float> pelvis_max_offset_m;
  std::optional<float> pelvis_max_speed_mps;  // meters per second
  std::optional<float> step_min_height_m;
  std::optional<float> step_max_height_m;
  std::optional<bool> plant_prediction;
  std::optional<float> contact_height_m;
  std::optional<float> contact_release_height_m;
  std::optional<float> contact_speed_mps;
  std::optional<float> contact_release_speed_mps;
  std::optional<float> capsule_radius_m;
  std::optional<float> step_look_ahead_s;  // seconds of travel
  std::optional<float> leg_length_m;
  std::optional<float> planted_max_speed_mps;  // meters per second (0, 20]
};

// One animated foot: the IK goal as the animation has it (Unity's GetIKPosition/Rotation).
struct FootPose {
  Vec3 ankle_position;  // animated ankle joint, world position
  Quat ankle_rotation;  // animated ankle rotation, world (a foot's forward/up: see engine_frame.h)
  std::optional<Vec3> toe_position;     // animated toe-base joint, world; needed by kToes
  std::optional<float> contact_weight;  // animation contact curve 0..1; unset: server derives it
  std::optional<Vec3> hip_position;     // animated hip joint, world: exact pelvis and reach
  std::optional<float> leg_length_m;    // thigh + shin, meters in every engine frame (like the
                                        // settings); unset: the settings' leg length
};

// One character's animated pose for this frame.
struct CharacterPose {
  uint64_t character_id = 0;   // chosen by the engine; keys per-character state on a stream
  Vec3 root_position;          // capsule bottom center, world position
  Quat root_rotation;          // world
  Vec3 root_velocity;          // world, length unit per second
  std::vector<FootPose> feet;  // any number of legs, answered in the same order
  // Per-character override. A frame with any override is always sent in the nested form.
  std::optional<SolverSettings> settings;
};

// Where a movable part of the level (an elevator, a platform, a deck: MeshChunk part_id, see
// Mesh::part_id) stands this frame, in the engine's frame: the transform that takes the part's
// mesh (as uploaded, in its local frame) to world. Parts never given one stand at identity.
struct PartTransform {
  uint32_t part_id = 0;  // >= 1
  Vec3 position;         // the part's origin, world position
  Quat rotation;         // world rotation (local -> world)
  // World, length unit per second, of the origin; unset: derived by the server on a stream.
  std::optional<Vec3> velocity;
  // World, radians per second about the origin (engine axes and handedness); unset: derived.
  std::optional<Vec3> angular_velocity;
};

// All characters of one engine frame.
struct PoseFrame {
  std::string level_id;  // empty: the Session's SessionOptions::level_id
  // Increasing on a stream, echoed in the answer. 0: the Session picks the previous id + 1.
  uint64_t frame_id = 0;
  double time_s = 0.0;  // the engine's clock for this frame, seconds (drives smoothing, blends)
  // Sticky: applies from this frame on, on top of earlier frames' and SessionOptions::settings.
  // The Session sends the merged set until the server has applied it (again after a
  // reconnect); settings the server refuses come back as that frame's error (kInvalidArgument)
  // and are dropped, leaving the last accepted set in force.
  std::optional<SolverSettings> settings;
  std::vector<CharacterPose> characters;
  // The parts that moved since the last frame. The Session keeps the last transform of every
  // part and sends them all with each frame (a dropped frame or a reconnect loses none; a part
  // no longer sent stands still, re-sent without the velocities it was given: the server then
  // derives zero); an answer refusing a part id
  // (the level does not have it) makes it forget them all.
  std::vector<PartTransform> parts;
};

// One corrected foot: what to hand to the engine's IK.
struct FootCorrection {
  Vec3 ik_position;              // IK goal to set (SetIKPosition), world position
  Quat ik_rotation;              // IK rotation to set (SetIKRotation), world
  float position_weight = 0.0f;  // blend 0..1 (SetIKPositionWeight); 0 = the animation as is
  float rotation_weight = 0.0f;  // blend 0..1 (SetIKRotationWeight)
  bool grounded = false;         // ground found within the ray range on the IK layers
  Vec3 ground_point;             // where the sole meets the ground, world position
  Vec3 ground_normal;            // fitted ground normal, world, unit
  uint32_t ground_layer = 0;
  bool locked = false;           // pinned by foot locking (stream only)
  float contact_weight = 0.0f;   // contact weight the solver used, 0..1
  bool plant_predicted = false;  // a swinging foot's predicted landing is below
  Vec3 plant_point;              // world position (packed answers: set when plant_predicted)
  Vec3 plant_normal;             // world, unit (absent from packed answers: then (0, 0, 0))
  float plant_time_s = 0.0f;     // seconds until the predicted plant
  uint32_t ground_part_id = 0;   // the movable part the foot stands on (0: static ground)
  Vec3 ground_velocity;          // of the ground at ground_point, world, length unit per second:
                                 // what the character controller carries (zero on static ground)
};

// What lies under and ahead of a character's capsule, on the body layers.
struct GroundProbe {
  bool grounded = false;
  float ground_height_m = 0.0f;  // ground height under the capsule, along world up
  Vec3 ground_normal;            // world, unit (absent from packed answers: then (0, 0, 0))
  SurfaceClass surface = SurfaceClass::kUnspecified;
  float slope_deg = 0.0f;  // degrees from horizontal
  bool step_ahead = false;
  float step_height_m = 0.0f;  // rise ahead above the current ground
  bool step_climbable = false;
  uint32_t ground_layer = 0;
};

struct CharacterCorrection {
  uint64_t character_id = 0;
  Vec3 pelvis_offset;                // add to the pelvis (hips) position; world displacement
  std::vector<FootCorrection> feet;  // same order as the request; empty when `error` is set
  std::string error;                 // empty when fine; else why this character was not solved
  GroundProbe ground;
};

// The answer to one PoseFrame.
struct CorrectionFrame {
  uint64_t frame_id = 0;                        // the PoseFrame this answers
  uint64_t level_version = 0;                   // version of the level it was solved against
  uint64_t server_time_us = 0;                  // time the server spent on it, microseconds
  std::vector<CharacterCorrection> characters;  // same order as the request
  uint64_t skipped_frames = 0;  // stream: pose frames the server dropped since the last answer
  // Stream: why the whole frame was not solved (unknown level, bad frame settings, too many
  // characters); empty when fine. error_code is the StatusCode value Correct would return.
  std::string error;
  int error_code = 0;
};

// A committed level on the server.
struct LevelInfo {
  std::string level_id;
  uint64_t version = 0;  // 1, +1 on every reload or replace of the same id
  uint64_t triangle_count = 0;
  uint64_t vertex_count = 0;
  Vec3 bounds_min;  // canonical frame, meters
  Vec3 bounds_max;  // canonical frame, meters
  uint64_t memory_bytes = 0;
  double build_ms = 0.0;                        // milliseconds to parse and build
  std::vector<uint64_t> layer_triangle_counts;  // entry i: triangles on layer i
  std::vector<uint32_t> part_ids;               // movable parts, increasing (empty: static)
};

// Maps names in a level file (or MeshChunk names) to a layer: shell glob, first match wins.
struct LayerRule {
  std::string pattern;
  uint32_t layer = 0;  // 0..31
};

struct LoadLevelRequest {
  std::string level_id;  // an existing id is replaced atomically (version + 1)
  std::string path;      // .obj, .gltf or .glb relative to the server's --asset-root
  std::vector<LayerRule> layer_rules;
};

// One named piece of collision mesh for UploadLevel. Any size: the client splits it into
// self-contained chunks (ClientOptions::upload_chunk_bytes).
struct Mesh {
  std::string name;
  std::optional<uint32_t> layer;  // 0..31; unset: layer rules on `name`, else 0
  std::vector<float> positions;   // x y z per vertex, world, in the request's frame and unit
  std::vector<uint32_t> indices;  // three per triangle, into this mesh's vertices
  // Movable part (0 = static). A part's positions are in its local frame (PartTransform moves
  // it); meshes with one part id form that part.
  uint32_t part_id = 0;
};

struct UploadLevelRequest {
  std::string level_id;                // an existing id is replaced atomically (version + 1)
  std::vector<LayerRule> layer_rules;  // applied to Mesh::name where Mesh::layer is unset
  std::vector<Mesh> meshes;
};

struct Ray {
  Vec3 origin;                         // world position
  Vec3 direction;                      // world, any non-zero length (normalized by the server)
  float max_distance_m = 0.0f;         // along the direction; 0 = 1000 m (canonical)
  std::optional<uint32_t> layer_mask;  // bit i = layer i; unset = all layers
};

struct RayHit {
  bool hit = false;
  float distance_m = 0.0f;  // from the origin along the normalized direction
  Vec3 point;               // world position
  Vec3 normal;              // world, unit, facing the ray's origin
  uint32_t layer = 0;
  uint32_t triangle_index = 0;  // in the level, in load order
  uint32_t part_id = 0;         // the movable part hit (0: static)
};

struct RaycastResult {
  std::vector<RayHit> hits;  // one per ray, same order
  uint64_t level_version = 0;
};

}  // namespace footfall

// Every proto <-> core conversion of the service ring, and the boundary validation of frames.
// Quaternions are converted by component name, never by position (glm::quat's constructor takes
// w first). Nothing here allocates per call once the DecodedFrame has been used for a frame of
// the same size (buffers are reused).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "footfall/v1/level.pb.h"
#include "footfall/v1/placement.pb.h"
#include "footfall/v1/types.pb.h"
#include "server/core/conventions.h"
#include "server/core/ground_query.h"
#include "server/core/settings.h"
#include "server/core/solver.h"
#include "server/core/status.h"
#include "server/level/level.h"
#include "server/level/mesh_data.h"
#include "server/service/limits.h"

namespace footfall::service {

namespace pb = ::footfall::v1;

glm::vec3 FromProto(const pb::Vec3& v);
glm::quat FromProto(const pb::Quat& q);
void ToProto(const glm::vec3& v, pb::Vec3* out);
void ToProto(const glm::quat& q, pb::Quat* out);

void ToProto(const level::LevelInfo& info, pb::LevelInfo* out);

// Layer rules; INVALID_ARGUMENT "layer_rules[2].layer is 40 (must be within [0, 31])".
core::StatusOr<std::vector<level::LayerRule>> FromProto(
    const google::protobuf::RepeatedPtrField<pb::LayerRule>& rules);

// Part rules of LoadLevel: INVALID_ARGUMENT "part_rules[1].part_id is 0 (must be >= 1)".
core::StatusOr<std::vector<level::PartRule>> PartRulesFromProto(
    const google::protobuf::RepeatedPtrField<pb::PartRule>& rules);

// Part transforms (PoseFrame.parts, RaycastRequest.parts), validated: finite, a non-zero
// rotation (unset = identity; normalized), part_id >= 1 ("parts[2].part_id is 0"). Velocities
// unset are zero here (a stream derives them: Session). `prefix` names the field.
core::Status FromProto(const google::protobuf::RepeatedPtrField<pb::PartTransform>& parts,
                       const char* prefix, std::vector<core::PartMotion>* out);

// Applies the fields that are set in `proto` on top of `*settings`, then validates the result
// (`prefix` names the field path in messages, e.g. "characters[3].settings.").
core::Status ApplySettings(const pb::SolverSettings& proto, const char* prefix,
                           core::SolverSettings* settings);

// Appends one UploadLevel chunk to `mesh` as its own group (explicit layer when set). Refuses
// (INVALID_ARGUMENT) "chunks[3].indices[12] is 912 (beyond 880 vertices in this chunk)",
// non-finite positions, a layer beyond 31, arrays not a multiple of 3.
core::Status AppendMeshChunk(const pb::MeshChunk& chunk, size_t chunk_index, level::MeshData* mesh);

// Rays of a RaycastRequest (direction normalized here; zero direction = a ray that misses).
core::Status FromProto(const pb::RaycastRequest& request, const Limits& limits,
                       std::vector<core::GroundRay>* rays);
void ToProto(const core::GroundHit& hit, pb::RayHit* out);

// A frame's characters in core types, validated. Reuse one per stream: vectors keep capacity.
struct DecodedCharacter {
  core::CharacterInput input;  // input.feet points into DecodedFrame::feet
  int settings_index = -1;     // -1: the frame's settings; else DecodedFrame::overrides[i]
  std::string error;           // non-empty: not solved; answered with this error
  uint32_t foot_count = 0;     // as requested (packed answers keep arrays aligned)
};
struct DecodedFrame {
  bool packed = false;
  core::SolverSettings settings;  // the frame's effective settings
  std::vector<core::FootInput> feet;
  std::vector<DecodedCharacter> characters;
  std::vector<core::SolverSettings> overrides;
  // PoseFrame.parts, validated (ids not yet checked against the level); per part: bit 0 velocity
  // given, bit 1 angular_velocity given.
  std::vector<core::PartMotion> parts;
  std::vector<uint8_t> parts_velocity_given;
  // Outputs, one per character (filled by the solver; reused across frames).
  std::vector<core::CharacterOutput> outputs;
};

// Decodes and validates `frame` (nested or packed) on top of `base_settings`. A bad character is
// marked with its own error ("characters[3].feet[1].ankle_position.y is NaN"); a bad frame
// (both forms, inconsistent packed arrays, invalid frame settings, too many characters) returns
// INVALID_ARGUMENT or RESOURCE_EXHAUSTED.
core::Status DecodeFrame(const pb::PoseFrame& frame, const core::SolverSettings& base_settings,
                         const Limits& limits, DecodedFrame* decoded);

// Writes the answer in the form the frame was asked in (nested or packed). Clears `out` first
// except for reusable capacity; sets characters / packed only (frame_id etc. are the caller's).
void EncodeCorrections(const DecodedFrame& decoded, pb::CorrectionFrame* out);

}  // namespace footfall::service

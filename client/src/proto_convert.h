// Every conversion between the client's plain types (footfall/types.h) and the v1 protos, in
// one place, with the engine-frame conversion applied on the way (engine_frame.h): the protos
// always hold the canonical frame. Quaternions by component name, never by position.
// Internal to the client library (never installed): public headers include no protobuf.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "footfall/engine_frame.h"
#include "footfall/status.h"
#include "footfall/types.h"
#include "footfall/v1/level.pb.h"
#include "footfall/v1/placement.pb.h"
#include "footfall/v1/types.pb.h"

namespace footfall::client {

namespace pb = ::footfall::v1;

void ToProto(const SolverSettings& settings, pb::SolverSettings* out);
void FromProto(const pb::SolverSettings& settings, SolverSettings* out);

// Whether any character carries its own settings (such a frame cannot be packed).
bool HasCharacterSettings(const PoseFrame& frame);

// Writes `frame` (in `engine_frame`) as a canonical PoseFrame, nested or packed (API.md:
// 10 root floats per character, 11 per foot, NaN toe x / weight = unset). Reuses `out`'s
// capacity; sets every field of `out` from `frame` (level_id and frame_id as given).
// Part transforms in `engine_frame` to canonical (positions and velocities like positions, the
// rotation as an operator, angular velocity as an axial vector). Clears `out` first.
void EncodeParts(const std::vector<PartTransform>& parts, EngineFrame engine_frame,
                 google::protobuf::RepeatedPtrField<pb::PartTransform>* out);
void EncodePoseFrame(const PoseFrame& frame, EngineFrame engine_frame, bool packed,
                     pb::PoseFrame* out);

// Reads an answer (nested or packed) into `out` in `engine_frame`, reusing its capacity. A
// packed answer carries no feet counts: `feet_counts` are those of the request it answers.
// kDataLoss when a packed answer does not fit them (the answer is then left empty).
Status DecodeCorrectionFrame(const pb::CorrectionFrame& in, EngineFrame engine_frame,
                             std::span<const uint32_t> feet_counts, CorrectionFrame* out);

void FromProto(const pb::LevelInfo& info, LevelInfo* out);
void ToProto(const LoadLevelRequest& request, pb::LoadLevelRequest* out);
void ToProto(const std::vector<LayerRule>& rules,
             google::protobuf::RepeatedPtrField<pb::LayerRule>* out);

// Rays and hits, converted between `engine_frame` and canonical.
void ToProto(const Ray& ray, EngineFrame engine_frame, pb::Ray* out);
void FromProto(const pb::RayHit& hit, EngineFrame engine_frame, RayHit* out);

// kInvalidArgument naming the mesh and index when `mesh` (meshes[mesh_index]) is not a valid
// triangle list: positions not a multiple of 3, indices not a multiple of 3, an index beyond the
// vertices, a non-finite position, a layer beyond 31.
Status ValidateMesh(const Mesh& mesh, size_t mesh_index);

// Writes triangles [first, first + count) of a validated `mesh` as one self-contained chunk:
// only the vertices those triangles use, re-indexed from 0, converted to canonical (winding kept
// counter-clockwise from the front when the frame mirrors). `remap` is scratch sized to the
// mesh's vertex count and filled with UINT32_MAX; it is left that way.
void EncodeMeshChunk(const Mesh& mesh, size_t first_triangle, size_t triangle_count,
                     EngineFrame engine_frame, std::vector<uint32_t>* remap, pb::MeshChunk* out);

}  // namespace footfall::client

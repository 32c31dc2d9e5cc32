// glTF 2.0 geometry (.gltf with external buffers or data URIs, .glb): every TRIANGLES primitive
// of every node of the default scene (all scenes when none is default), node transforms applied,
// indexed or not. Images are never loaded (missing textures are fine). Names: node, mesh and
// material names per primitive for layer rules.
#pragma once

#include <filesystem>
#include <string>

#include "server/core/status.h"
#include "server/level/level_file.h"
#include "server/level/mesh_data.h"

namespace footfall::level {

// Errors: INVALID_ARGUMENT "<display_name>: accessor 12: ..." (out of range, NaN/Inf, bad
// component type, truncated buffer, a GLB chunk length beyond the file); RESOURCE_EXHAUSTED over
// `limits`.
core::StatusOr<MeshData> LoadGltf(const std::filesystem::path& path,
                                  const std::string& display_name, const LoadLimits& limits);

// The same from bytes in memory (as read from a file named .glb when `glb`, else .gltf): the
// checks LoadGltf makes of the file's head and size, then the same parse. External buffers (URIs)
// resolve inside `base_dir` only (NOT_FOUND when it does not exist), under the same rules as the
// folder of a file. For tests and the fuzz targets.
core::StatusOr<MeshData> LoadGltfBytes(const std::string& bytes, bool glb,
                                       const std::filesystem::path& base_dir,
                                       const std::string& display_name, const LoadLimits& limits);

}  // namespace footfall::level

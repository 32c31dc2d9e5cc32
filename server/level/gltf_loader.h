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

}  // namespace footfall::level

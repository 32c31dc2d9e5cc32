// Wavefront OBJ geometry: v and f (polygons fan-triangulated, negative indices, v, v/vt, v//vn,
// v/vt/vn forms); o, g and usemtl names kept per group for layer rules; everything else ignored.
#pragma once

#include <string>
#include <string_view>

#include "server/core/status.h"
#include "server/level/level_file.h"
#include "server/level/mesh_data.h"

namespace footfall::level {

// Errors: INVALID_ARGUMENT "<display_name>:<line>: <what>" (bad number, index out of range,
// NaN/Inf vertex, no triangles, binary data); RESOURCE_EXHAUSTED over `limits`.
core::StatusOr<MeshData> ParseObj(std::string_view text, const std::string& display_name,
                                  const LoadLimits& limits);

}  // namespace footfall::level

// Wavefront OBJ geometry: v and f (polygons fan-triangulated, negative indices, v, v/vt, v//vn,
// v/vt/vn forms); o, g and usemtl names kept per group for layer rules; everything else ignored.
#pragma once

#include <string>
#include <string_view>

#include "server/core/status.h"
#include "server/level/level_file.h"
#include "server/level/mesh_data.h"

namespace footfall::level {

// INVALID_ARGUMENT "<display_name>:<line>: binary data, not OBJ text (...)" when `text` holds a
// NUL byte, or when its first 64 KiB are more than 1% control bytes; else OK. ParseObj runs it
// first; the file reader runs it on each block as it arrives, so binary data is refused from
// the file's first bytes.
core::Status CheckObjText(std::string_view text, const std::string& display_name);

// Errors: INVALID_ARGUMENT "<display_name>:<line>: <what>" (bad number, index out of range,
// NaN/Inf vertex, no triangles, binary data); RESOURCE_EXHAUSTED over `limits`.
core::StatusOr<MeshData> ParseObj(std::string_view text, const std::string& display_name,
                                  const LoadLimits& limits);

}  // namespace footfall::level

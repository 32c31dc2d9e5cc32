// Generated terrain for the level build benchmark: a rolling heightfield on a square grid of
// quads (two triangles each, shared vertices), like an outdoor level's ground.
#pragma once

#include <cstddef>

#include "server/level/mesh_data.h"

namespace footfall::bench {

// At least `min_triangles` triangles (the next n x n grid: 2 n^2 >= min_triangles), 0.5 m quads
// centered on the origin, heights from a few sines (amplitude about 3 m), one group "terrain".
level::MeshData MakeTerrain(size_t min_triangles);

}  // namespace footfall::bench

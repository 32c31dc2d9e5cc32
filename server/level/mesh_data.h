// MeshData: a triangle soup as the loaders produce it, before it becomes a Level.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace footfall::level {

// Maps names in a level file to a layer (footfall.v1.LayerRule). `pattern` is a shell glob
// (fnmatch) matched against every name a triangle carries; the first matching rule wins.
struct LayerRule {
  std::string pattern;
  uint32_t layer = 0;  // 0..31
};

// A run of consecutive triangles that share names (OBJ o/g/usemtl; glTF node/mesh/material).
struct MeshGroup {
  std::vector<std::string> names;
  uint32_t first_triangle = 0;
  uint32_t triangle_count = 0;
  // Layer given explicitly (UploadLevel chunk with `layer` set), which overrides the rules.
  int32_t explicit_layer = -1;
};

struct MeshData {
  std::vector<float> positions;         // x y z per vertex, world space, meters
  std::vector<uint32_t> indices;        // 3 per triangle, into `positions` / 3
  std::vector<MeshGroup> groups;        // cover [0, triangle count) in order; may be empty
  size_t triangle_count() const { return indices.size() / 3; }
  size_t vertex_count() const { return positions.size() / 3; }
};

// Layer of every triangle: explicit layer, else the first rule matching one of its group's names,
// else 0. Rules must have layer <= 31 (checked by the caller).
std::vector<uint8_t> AssignLayers(const MeshData& mesh, const std::vector<LayerRule>& rules);

}  // namespace footfall::level

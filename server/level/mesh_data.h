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
  // Movable part these triangles belong to (0 = static): an UploadLevel chunk's part_id.
  uint32_t part_id = 0;
};

// Declares movable parts at load (footfall.v1.PartRule): triangles whose group carries a name
// matching `pattern` (fnmatch) form part `part_id` (>= 1); the first matching rule wins.
struct PartRule {
  std::string pattern;
  uint32_t part_id = 0;
};

struct MeshData {
  std::vector<float> positions;   // x y z per vertex, world space, meters
  std::vector<uint32_t> indices;  // 3 per triangle, into `positions` / 3
  std::vector<MeshGroup> groups;  // cover [0, triangle count) in order; may be empty
  // Movable part of each triangle (0 = static; AssignParts), or empty: every triangle static.
  // A part's positions are in its local frame (world at identity).
  std::vector<uint32_t> part_ids;
  size_t triangle_count() const { return indices.size() / 3; }
  size_t vertex_count() const { return positions.size() / 3; }
};

// Layer of every triangle: explicit layer, else the first rule matching one of its group's names,
// else 0. Rules must have layer <= 31 (checked by the caller).
std::vector<uint8_t> AssignLayers(const MeshData& mesh, const std::vector<LayerRule>& rules);

// Part of every triangle: the group's part_id when non-zero, else the first rule matching one of
// its group's names, else 0 (static). Empty when every triangle is static.
std::vector<uint32_t> AssignParts(const MeshData& mesh, const std::vector<PartRule>& rules);

}  // namespace footfall::level

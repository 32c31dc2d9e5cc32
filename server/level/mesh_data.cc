#include "server/level/mesh_data.h"

#include <fnmatch.h>

#include <algorithm>

namespace footfall::level {

namespace {

// The layer of one group: its explicit layer, else the first rule whose glob matches any of its
// names, else 0.
uint8_t GroupLayer(const MeshGroup& group, const std::vector<LayerRule>& rules) {
  if (group.explicit_layer >= 0) return static_cast<uint8_t>(group.explicit_layer);
  for (const LayerRule& rule : rules) {
    for (const std::string& name : group.names) {
      if (fnmatch(rule.pattern.c_str(), name.c_str(), 0) == 0) {
        return static_cast<uint8_t>(rule.layer);
      }
    }
  }
  return 0;
}

// The part of one group: its own part_id, else the first rule whose glob matches any of its names,
// else 0.
uint32_t GroupPart(const MeshGroup& group, const std::vector<PartRule>& rules) {
  if (group.part_id != 0) return group.part_id;
  for (const PartRule& rule : rules) {
    for (const std::string& name : group.names) {
      if (fnmatch(rule.pattern.c_str(), name.c_str(), 0) == 0) return rule.part_id;
    }
  }
  return 0;
}

}  // namespace

std::vector<uint32_t> AssignParts(const MeshData& mesh, const std::vector<PartRule>& rules) {
  const size_t triangle_count = mesh.triangle_count();
  std::vector<uint32_t> parts;
  for (const MeshGroup& group : mesh.groups) {
    const size_t begin = std::min<size_t>(group.first_triangle, triangle_count);
    const size_t end = std::min<size_t>(begin + group.triangle_count, triangle_count);
    const uint32_t part = begin == end ? 0 : GroupPart(group, rules);
    if (part == 0) continue;
    if (parts.empty()) parts.assign(triangle_count, 0);
    std::fill(parts.begin() + static_cast<std::ptrdiff_t>(begin),
              parts.begin() + static_cast<std::ptrdiff_t>(end), part);
  }
  return parts;
}

std::vector<uint8_t> AssignLayers(const MeshData& mesh, const std::vector<LayerRule>& rules) {
  const size_t triangle_count = mesh.triangle_count();
  std::vector<uint8_t> layers(triangle_count, 0);
  for (const MeshGroup& group : mesh.groups) {
    // Groups are documented to cover the mesh in order; clamp anyway so a loader bug cannot
    // write out of bounds.
    const size_t begin = std::min<size_t>(group.first_triangle, triangle_count);
    const size_t end = std::min<size_t>(begin + group.triangle_count, triangle_count);
    if (begin == end) continue;
    std::fill(layers.begin() + static_cast<std::ptrdiff_t>(begin),
              layers.begin() + static_cast<std::ptrdiff_t>(end), GroupLayer(group, rules));
  }
  return layers;
}

}  // namespace footfall::level

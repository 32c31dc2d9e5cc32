// Generated terrain for the sweep (issue 10): seeded, deterministic levels of the kinds a game
// puts under a character's feet, so that the solver is measured on ground nobody tuned it on.
//
//   noise   a heightfield: the sum of kNoiseWaves sinusoids of one wavelength in seeded random
//           directions and phases, scaled to the peak amplitude; 5 cm cells or finer (a sixth of
//           the wavelength)
//   slope   a plane inclined by angle_deg, rising toward heading_deg (0 = +X, 90 = +Z)
//   stairs  a flight of steps rising along +X (rise_m, tread_m; vertical risers), with landings
//           at both ends
//   curbs   flat ground with curbs (rise_m high, 0.3 m deep, every tread_m) along +Z
//   mixed   noise, a slope and curbs in one level
// Every level is a square of size_m on a side around `origin_m` (ground at origin_m.y), all on
// layer 0 and in one group named after the terrain. `origin_m` far from 0 measures float
// precision (the mixed terrains stand kilometers away).
//
// Names: "gen:<name>" in a level path selects a generated terrain (LoadReplayLevel).
#pragma once

#include <cstdint>
#include <glm/vec3.hpp>
#include <string>
#include <vector>

#include "server/core/status.h"
#include "server/level/mesh_data.h"

namespace footfall::replay {

enum class TerrainKind : uint8_t { kNoise, kSlope, kStairs, kCurbs, kMixed };

inline constexpr int kNoiseWaves = 6;
inline constexpr const char* kGeneratedPrefix = "gen:";

struct TerrainSpec {
  std::string name;  // file-name safe: "noise_a10_w1", "stairs_r15_t30", ...
  TerrainKind kind = TerrainKind::kNoise;
  float amplitude_m = 0.1f;   // noise: peak height above and below the base, meters
  float wavelength_m = 1.0f;  // noise, meters
  float angle_deg = 10.0f;    // slope: incline, degrees
  float heading_deg = 0.0f;   // slope: direction it rises toward, degrees
  float rise_m = 0.15f;       // stairs and curbs: step height, meters
  float tread_m = 0.3f;       // stairs: tread depth; curbs: spacing, meters
  float size_m = 12.0f;       // side of the square level, meters
  glm::vec3 origin_m{0.0f};   // center of the level, world, meters
  uint32_t seed = 1;
};

// The sweep's terrains: noise at 2, 5, 10 and 30 cm over wavelengths 0.3 to 5 m, slopes of 5 to
// 35 degrees at several headings, stairs with rises 8 to 22 cm and treads 22 to 40 cm, curbs, and
// two mixed levels kilometers from the origin.
std::vector<TerrainSpec> SweepTerrains();

// The terrain of SweepTerrains() called `name` (without the "gen:" prefix), or NOT_FOUND listing
// the names.
core::StatusOr<TerrainSpec> FindTerrain(const std::string& name);

// The mesh of a terrain (triangles wound counter-clockwise seen from above: up-facing normals).
level::MeshData MakeTerrainMesh(const TerrainSpec& spec);

}  // namespace footfall::replay

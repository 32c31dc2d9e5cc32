// What every fuzz target checks besides "no crash": a refusal's message stays bounded whatever
// the input (defect 3 of issue 11), an accepted mesh is self-consistent, and records split from
// the fuzzer's bytes the same way in every target.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>
#include <vector>

#include "server/core/status.h"
#include "server/level/mesh_data.h"

namespace footfall::fuzz {

// Longer than any message we build from quoted input (QuoteInput: ~430 bytes per quote).
inline constexpr size_t kMaxMessageBytes = 4096;

// Aborts (a libFuzzer crash, with the input saved) with `what` when `ok` is false.
inline void Require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz check failed: %s\n", what);
    std::abort();
  }
}

inline void RequireBoundedMessage(const core::Status& status) {
  if (status.message().size() > kMaxMessageBytes) {
    std::fprintf(stderr, "status message of %zu bytes: %.200s...\n", status.message().size(),
                 status.message().c_str());
    std::abort();
  }
}

// An accepted mesh: whole triangles, every index inside, every coordinate finite, groups in
// order inside [0, triangle count).
inline void RequireValidMesh(const level::MeshData& mesh) {
  Require(mesh.positions.size() % 3 == 0, "positions not a multiple of 3");
  Require(mesh.indices.size() % 3 == 0, "indices not a multiple of 3");
  Require(!mesh.indices.empty(), "an accepted mesh without triangles");
  for (uint32_t i : mesh.indices) Require(i < mesh.vertex_count(), "index beyond the vertices");
  for (float v : mesh.positions) Require(std::isfinite(v), "non-finite position");
  uint64_t next = 0;
  for (const level::MeshGroup& g : mesh.groups) {
    Require(g.first_triangle >= next, "groups overlap or go backwards");
    next = uint64_t{g.first_triangle} + g.triangle_count;
    Require(next <= mesh.triangle_count(), "a group beyond the triangles");
  }
}

// Splits `data` into records, each a 2-byte little-endian length and that many bytes; a
// length beyond the end takes what is left. At most `max_records`.
inline std::vector<std::string_view> SplitRecords(const uint8_t* data, size_t size,
                                                  size_t max_records) {
  std::vector<std::string_view> records;
  size_t at = 0;
  while (at + 2 <= size && records.size() < max_records) {
    size_t length = size_t{data[at]} | size_t{data[at + 1]} << 8;
    at += 2;
    if (length > size - at) length = size - at;
    records.emplace_back(reinterpret_cast<const char*>(data + at), length);
    at += length;
  }
  return records;
}

}  // namespace footfall::fuzz

// Limits the service enforces at its boundary. Every one is a server flag (main.cc) with the
// safe default given here.
#pragma once

#include <cstdint>

namespace footfall::service {

struct Limits {
  uint32_t max_characters_per_frame = 20'000;  // more: RESOURCE_EXHAUSTED for the frame
  uint32_t max_feet_per_character = 16;        // more: that character's error
  uint32_t max_rays_per_request = 1'000'000;   // Raycast; more: RESOURCE_EXHAUSTED
  float max_coordinate_m = 1.0e6f;             // |x|, |y|, |z| of any position, meters
  float max_speed_mps = 1.0e4f;                // |root_velocity|, meters per second
  float quaternion_tolerance = 1.0e-2f;        // accepted | |q| - 1 |
  uint64_t max_upload_bytes = 1ull << 30;      // UploadLevel, all chunks together, bytes
  uint64_t max_triangles = 50'000'000;         // per level (load or upload)
  uint32_t max_levels = 64;                    // levels held at once
  int max_message_bytes = 64 << 20;            // gRPC receive limit per message, bytes
  double character_idle_s = 10.0;              // stream: forget characters absent this long
  // StreamCorrections streams open at once, all clients together; more: RESOURCE_EXHAUSTED.
  uint32_t max_streams = 10'000;
  // ... from one connection (one gRPC peer address; on a unix socket every client has the same
  // peer address, so there this is a second total). More: RESOURCE_EXHAUSTED.
  uint32_t max_streams_per_connection = 1'000;
  // UploadLevel / LoadLevel calls in progress at once; more: refused at once, RESOURCE_EXHAUSTED.
  uint32_t max_concurrent_uploads = 16;
  uint32_t max_concurrent_loads = 4;
  // An UploadLevel call open longer than this (seconds, from its start), or receiving no message
  // for upload_max_idle_s (seconds), is ended with RESOURCE_EXHAUSTED naming the limit; nothing
  // of it is committed. Checked by a watchdog thread, so the idle limit ends a client that holds
  // the stream open and sends nothing. The build after the last chunk is not counted as idle
  // and is not cut by the open limit (by then the client has finished sending).
  double upload_max_open_s = 600.0;
  double upload_max_idle_s = 30.0;
  // LevelInfo.memory_bytes of all levels held, summed (bytes); a load or upload that would go
  // over it is refused with RESOURCE_EXHAUSTED and the previous version of its id stays served.
  // A replace counts the difference between the new and the old version.
  uint64_t max_level_bytes = 4ull << 30;
};

}  // namespace footfall::service

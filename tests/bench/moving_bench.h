// footfall-bench section "moving" (issue 14): one frame of moving ground against the same frame
// on static ground, in one run, and the memory of a level with 1,000 movable parts.
#pragma once

#include <cstddef>
#include <cstdint>

namespace footfall::bench {

struct MovingFigures {
  size_t parts = 0;                    // moving parts recommitted every frame
  size_t characters = 0;               // solved every frame (stateful, 2 feet, default settings)
  double static_frame_us = 0.0;        // median thread CPU time of the static frame
  double moving_frame_us = 0.0;        // set 100 transforms + recommit the top level + solve
  double recommit_us = 0.0;            // of which the transforms and the top-level commit
  double moving_over_static = 0.0;     // median of the per-pass ratios (target <= 1.3)
  uint64_t parts_level_bytes = 0;      // LevelInfo.memory_bytes, level with 1,000 parts
  uint64_t static_level_bytes = 0;     // the same triangles, all static
  uint64_t posed_top_level_bytes = 0;  // one stream's top-level scene of the 1,000 parts
};

MovingFigures MeasureMoving(bool quick);

}  // namespace footfall::bench

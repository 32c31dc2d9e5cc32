// Solving all characters of one decoded frame against one level snapshot: inline when the frame
// is small, split across the WorkerPool when it is large.
#pragma once

#include <cstddef>
#include <functional>
#include <span>

#include "server/core/ground_query.h"
#include "server/core/solver.h"
#include "server/service/proto_convert.h"
#include "server/service/worker_pool.h"

namespace footfall::service {

// Solves characters [begin, end) of `frame` (those without an error). `states` is empty
// (stateless) or holds one state per character of the frame.
void SolveCharacters(const core::GroundQuery& ground, std::span<core::CharacterState* const> states,
                     size_t begin, size_t end, DecodedFrame* frame);

struct FrameSolver {
  WorkerPool* pool = nullptr;    // nullptr: always inline
  size_t inline_max_feet = 512;  // frames with at most this many feet are solved inline
  size_t feet_per_chunk = 128;   // pool chunk size, feet

  // Solves the whole frame, then calls done(). Returns true when it ran inline (done() already
  // called on this thread); false when split across the pool (this thread solves chunks too;
  // done() runs on whichever thread finishes last, possibly this one before Solve returns).
  // `ground`, `frame` and `states` must stay valid until done() is called.
  bool Solve(const core::GroundQuery& ground, std::span<core::CharacterState* const> states,
             DecodedFrame* frame, std::function<void()> done) const;
};

}  // namespace footfall::service

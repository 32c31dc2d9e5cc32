// BenchCharacters as PoseFrames, in either wire form of API.md: nested (one CharacterPose per
// character) or packed (structure of arrays). The caller sets level_id, frame_id and time_s.
#pragma once

#include <span>
#include <string_view>

#include "footfall/v1/placement.pb.h"
#include "tests/bench/characters.h"

namespace footfall::bench {

enum class WireForm { kNested, kPacked };
std::string_view WireFormName(WireForm form);  // "nested" / "packed"

// Replaces the characters of `frame` (both forms cleared first).
void FillFrame(std::span<const BenchCharacter> characters, WireForm form,
               ::footfall::v1::PoseFrame* frame);

// Feet answered in `answer` (either form), and the number of characters or whole-frame errors
// it reports (0 when the frame was answered cleanly).
size_t AnsweredFeet(const ::footfall::v1::CorrectionFrame& answer);
size_t AnswerErrors(const ::footfall::v1::CorrectionFrame& answer);

}  // namespace footfall::bench

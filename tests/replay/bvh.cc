#include "tests/replay/bvh.h"

#include <fmt/format.h>

#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <glm/gtc/quaternion.hpp>
#include <optional>
#include <sstream>
#include <system_error>

namespace footfall::replay {

namespace {

bool EqualsIgnoreCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) !=
        std::tolower(static_cast<unsigned char>(b[i]))) {
      return false;
    }
  }
  return true;
}

std::optional<BvhChannel> ParseChannel(std::string_view word) {
  static constexpr std::pair<std::string_view, BvhChannel> kNames[] = {
      {"Xposition", BvhChannel::kXposition}, {"Yposition", BvhChannel::kYposition},
      {"Zposition", BvhChannel::kZposition}, {"Xrotation", BvhChannel::kXrotation},
      {"Yrotation", BvhChannel::kYrotation}, {"Zrotation", BvhChannel::kZrotation}};
  for (const auto& [name, channel] : kNames) {
    if (EqualsIgnoreCase(word, name)) return channel;
  }
  return std::nullopt;
}

// Whitespace-separated words with the line each starts on. Braces are words of their own even
// when glued to a name ("Hips{").
class Tokenizer {
 public:
  explicit Tokenizer(std::string_view text) : text_(text) {}

  // The next word without consuming it; empty at the end of the text.
  std::string_view Peek() {
    SkipSpace();
    return WordAt(pos_);
  }
  std::string_view Next() {
    std::string_view word = Peek();
    pos_ += word.size();
    return word;
  }
  // Line of the next word (1-based).
  int line() {
    SkipSpace();
    return line_;
  }
  // Everything up to the end of the current line (a joint name may contain spaces).
  std::string_view RestOfLine() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t')) ++pos_;
    const size_t begin = pos_;
    while (pos_ < text_.size() && text_[pos_] != '\n' && text_[pos_] != '\r' &&
           text_[pos_] != '{') {
      ++pos_;
    }
    std::string_view rest = text_.substr(begin, pos_ - begin);
    while (!rest.empty() && std::isspace(static_cast<unsigned char>(rest.back()))) {
      rest.remove_suffix(1);
    }
    return rest;
  }

 private:
  void SkipSpace() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }
  std::string_view WordAt(size_t pos) const {
    if (pos >= text_.size()) return {};
    if (text_[pos] == '{' || text_[pos] == '}') return text_.substr(pos, 1);
    size_t end = pos;
    while (end < text_.size() && !std::isspace(static_cast<unsigned char>(text_[end])) &&
           text_[end] != '{' && text_[end] != '}') {
      ++end;
    }
    return text_.substr(pos, end - pos);
  }

  std::string_view text_;
  size_t pos_ = 0;
  int line_ = 1;
};

class Parser {
 public:
  Parser(std::string_view text, const std::string& source) : tokens_(text), source_(source) {}

  core::StatusOr<BvhClip> Parse() {
    if (!Expect("HIERARCHY")) return error_;
    while (EqualsIgnoreCase(tokens_.Peek(), "ROOT")) {
      tokens_.Next();
      if (!ParseJoint(-1)) return error_;
    }
    if (clip_.joints.empty()) return Fail(fmt::format("expected ROOT, found '{}'", Shown()));
    if (!Expect("MOTION")) return error_;
    if (!Expect("Frames:")) return error_;
    double frames = 0.0;
    const int frames_line = tokens_.line();
    if (!Number(&frames, "the frame count")) return error_;
    if (frames < 0.0 || frames != std::floor(frames) || frames > 1e8) {
      Failed(frames_line, fmt::format("Frames: {} is not a frame count", frames));
      return error_;
    }
    clip_.frame_count = static_cast<size_t>(frames);
    if (!Expect("Frame")) return error_;
    if (!Expect("Time:")) return error_;
    const int time_line = tokens_.line();
    if (!Number(&clip_.frame_time_s, "the frame time")) return error_;
    if (!(clip_.frame_time_s > 0.0)) {
      Failed(time_line, fmt::format("Frame Time: {} must be > 0 seconds", clip_.frame_time_s));
      return error_;
    }
    clip_.motion.resize(clip_.frame_count * clip_.channel_count);
    for (size_t i = 0; i < clip_.motion.size(); ++i) {
      if (tokens_.Peek().empty()) {
        return Fail(fmt::format("frame {} has {} of {} values: the file ends early",
                                i / clip_.channel_count, i % clip_.channel_count,
                                clip_.channel_count));
      }
      double value = 0.0;
      if (!Number(&value, fmt::format("frame {} value {}", i / clip_.channel_count,
                                      i % clip_.channel_count))) {
        return error_;
      }
      clip_.motion[i] = static_cast<float>(value);
    }
    if (!tokens_.Peek().empty()) {
      return Fail(fmt::format("'{}' after the last of {} frames", Shown(), clip_.frame_count));
    }
    return std::move(clip_);
  }

 private:
  // After ROOT or JOINT: name body.
  bool ParseJoint(int parent) {
    const int line = tokens_.line();
    std::string name(tokens_.RestOfLine());
    if (name.empty()) return Failed(line, "a joint without a name");
    BvhJoint joint;
    joint.name = std::move(name);
    joint.parent = parent;
    const int index = static_cast<int>(clip_.joints.size());
    clip_.joints.push_back(std::move(joint));
    if (!Expect("{")) return false;
    if (!ParseOffset(&clip_.joints[index].offset)) return false;
    if (EqualsIgnoreCase(tokens_.Peek(), "CHANNELS")) {
      tokens_.Next();
      const int count_line = tokens_.line();
      double count = 0.0;
      if (!Number(&count, "the channel count")) return false;
      if (count < 0.0 || count > 6.0 || count != std::floor(count)) {
        return Failed(count_line, fmt::format("CHANNELS {} (must be 0..6)", count));
      }
      BvhJoint& j = clip_.joints[index];
      j.first_channel = clip_.channel_count;
      for (int c = 0; c < static_cast<int>(count); ++c) {
        const int channel_line = tokens_.line();
        const std::string_view word = tokens_.Next();
        const std::optional<BvhChannel> channel = ParseChannel(word);
        if (!channel) {
          return Failed(channel_line,
                        fmt::format("joint '{}' channel {} of {} is '{}' (expected X/Y/Z "
                                    "position or rotation)",
                                    j.name, c + 1, count, word));
        }
        j.channels.push_back(*channel);
      }
      clip_.channel_count += j.channels.size();
    }
    while (true) {
      const std::string_view word = tokens_.Peek();
      if (word == "}") {
        tokens_.Next();
        return true;
      }
      if (EqualsIgnoreCase(word, "JOINT")) {
        tokens_.Next();
        if (!ParseJoint(index)) return false;
      } else if (EqualsIgnoreCase(word, "End")) {
        tokens_.Next();
        if (!Expect("Site")) return false;
        if (!Expect("{")) return false;
        BvhJoint end;
        end.name = clip_.joints[index].name + "/End";
        end.parent = index;
        end.end_site = true;
        if (!ParseOffset(&end.offset)) return false;
        if (!Expect("}")) return false;
        clip_.joints.push_back(std::move(end));
      } else {
        Fail(fmt::format("in joint '{}': expected JOINT, End Site or '}}', found '{}'",
                         clip_.joints[index].name, Shown()));
        return false;
      }
    }
  }

  bool ParseOffset(glm::vec3* offset) {
    if (!Expect("OFFSET")) return false;
    for (int axis = 0; axis < 3; ++axis) {
      double v = 0.0;
      if (!Number(&v, "an OFFSET coordinate")) return false;
      (*offset)[axis] = static_cast<float>(v);
    }
    return true;
  }

  bool Expect(std::string_view keyword) {
    if (EqualsIgnoreCase(tokens_.Peek(), keyword)) {
      tokens_.Next();
      return true;
    }
    Fail(fmt::format("expected {}, found '{}'", keyword, Shown()));
    return false;
  }

  bool Number(double* value, std::string_view what) {
    const int line = tokens_.line();
    const std::string_view word = tokens_.Next();
    const char* begin = word.data();
    const char* end = word.data() + word.size();
    if (begin != end && *begin == '+') ++begin;
    const auto [ptr, ec] = std::from_chars(begin, end, *value);
    if (word.empty() || ec != std::errc() || ptr != end || !std::isfinite(*value)) {
      return Failed(line, fmt::format("expected a number for {}, found '{}'", what,
                                      word.empty() ? "end of file" : std::string(word)));
    }
    return true;
  }

  std::string Shown() {
    const std::string_view word = tokens_.Peek();
    return word.empty() ? "end of file" : std::string(word);
  }

  core::Status Fail(const std::string& message) {
    Failed(tokens_.line(), message);
    return error_;
  }
  bool Failed(int line, const std::string& message) {
    error_ = core::InvalidArgument(fmt::format("{}:{}: {}", source_, line, message));
    return false;
  }

  Tokenizer tokens_;
  const std::string& source_;
  BvhClip clip_;
  core::Status error_;
};

glm::quat AxisRotation(BvhChannel channel, float degrees) {
  const float radians = glm::radians(degrees);
  switch (channel) {
    case BvhChannel::kXrotation:
      return glm::angleAxis(radians, glm::vec3(1, 0, 0));
    case BvhChannel::kYrotation:
      return glm::angleAxis(radians, glm::vec3(0, 1, 0));
    case BvhChannel::kZrotation:
      return glm::angleAxis(radians, glm::vec3(0, 0, 1));
    default:
      return glm::quat(1.0f, 0.0f, 0.0f, 0.0f);
  }
}

}  // namespace

int BvhClip::FindJoint(std::string_view name) const {
  for (size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

core::StatusOr<BvhClip> ParseBvh(std::string_view text, const std::string& source_name) {
  return Parser(text, source_name).Parse();
}

core::StatusOr<BvhClip> LoadBvhFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return core::NotFound(fmt::format("{}: cannot open", path.string()));
  std::ostringstream text;
  text << in.rdbuf();
  return ParseBvh(text.str(), path.filename().string());
}

void ComputePose(const BvhClip& clip, size_t frame, float unit_scale, BvhPose* pose) {
  const size_t n = clip.joints.size();
  pose->positions_m.resize(n);
  pose->rotations.resize(n);
  const float* values = clip.FrameValues(frame);
  for (size_t i = 0; i < n; ++i) {
    const BvhJoint& joint = clip.joints[i];
    glm::vec3 translation = joint.offset;
    glm::quat rotation(1.0f, 0.0f, 0.0f, 0.0f);
    for (size_t c = 0; c < joint.channels.size(); ++c) {
      const float v = values[joint.first_channel + c];
      switch (joint.channels[c]) {
        case BvhChannel::kXposition:
          translation.x += v;
          break;
        case BvhChannel::kYposition:
          translation.y += v;
          break;
        case BvhChannel::kZposition:
          translation.z += v;
          break;
        default:
          rotation = rotation * AxisRotation(joint.channels[c], v);
          break;
      }
    }
    translation *= unit_scale;
    if (joint.parent < 0) {
      pose->positions_m[i] = translation;
      pose->rotations[i] = glm::normalize(rotation);
    } else {
      const auto p = static_cast<size_t>(joint.parent);
      pose->positions_m[i] = pose->positions_m[p] + pose->rotations[p] * translation;
      pose->rotations[i] = glm::normalize(pose->rotations[p] * rotation);
    }
  }
}

}  // namespace footfall::replay

// Wavefront OBJ geometry. One pass over the text with std::from_chars, no iostreams and no
// per-line allocation: a million triangles parse in a fraction of a second.
#include "server/level/obj_loader.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "server/level/quote_input.h"

namespace footfall::level {
namespace {

// The head of the file that is sniffed for binary data; more than kMaxNonTextPerMille control
// bytes in it (per mille) and the file is refused as not text. A NUL anywhere refuses it.
constexpr size_t kSniffBytes = 64 * 1024;
constexpr size_t kMaxNonTextPerMille = 10;

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// Control bytes other than whitespace, and DEL: never part of an OBJ text.
bool IsNonText(unsigned char c) {
  return (c < 0x20 && c != '\t' && c != '\n' && c != '\r' && c != '\v' && c != '\f') || c == 0x7f;
}

std::string_view TrimRight(std::string_view s) {
  while (!s.empty() && IsSpace(s.back())) s.remove_suffix(1);
  return s;
}

std::string_view TrimLeft(std::string_view s) {
  while (!s.empty() && IsSpace(s.front())) s.remove_prefix(1);
  return s;
}

// Splits the next whitespace-separated token off the front of `rest` (empty at the end).
std::string_view NextToken(std::string_view& rest) {
  rest = TrimLeft(rest);
  size_t n = 0;
  while (n < rest.size() && !IsSpace(rest[n])) ++n;
  std::string_view token = rest.substr(0, n);
  rest.remove_prefix(n);
  return token;
}

size_t LineOfOffset(std::string_view text, size_t offset) {
  return 1 + static_cast<size_t>(std::count(text.begin(), text.begin() + offset, '\n'));
}

std::string HexByte(unsigned char c) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "0x%02x", c);
  return buf;
}

enum class NumberResult { kOk, kBad, kOutOfRange };

// Parses a whole token as a float (a leading '+' is accepted). Values too small for a float
// flush towards zero; values too large are kOutOfRange. NaN and Inf parse and are left to the
// caller to refuse.
NumberResult ParseFloat(std::string_view token, float* out) {
  const char* first = token.data();
  const char* last = first + token.size();
  if (first != last && *first == '+') ++first;
  auto [ptr, ec] = std::from_chars(first, last, *out);
  if (ec == std::errc::result_out_of_range) {
    double wide = 0.0;
    auto [wide_ptr, wide_ec] = std::from_chars(first, last, wide);
    if (wide_ec != std::errc() || wide_ptr != last) return NumberResult::kOutOfRange;
    if (std::fabs(wide) >= 1.0) return NumberResult::kOutOfRange;
    *out = static_cast<float>(wide);
    return NumberResult::kOk;
  }
  return ec == std::errc() && ptr == last ? NumberResult::kOk : NumberResult::kBad;
}

}  // namespace

core::Status CheckObjText(std::string_view text, const std::string& display_name) {
  const auto refuse = [&](size_t offset, const std::string& what) {
    return core::InvalidArgument(display_name + ":" + std::to_string(LineOfOffset(text, offset)) +
                                 ": binary data, not OBJ text (" + what + ")");
  };
  if (const void* nul = std::memchr(text.data(), '\0', text.size())) {
    const size_t offset = static_cast<const char*>(nul) - text.data();
    return refuse(offset, "NUL byte at file offset " + std::to_string(offset));
  }
  const size_t sniff = std::min(text.size(), kSniffBytes);
  size_t non_text = 0;
  size_t first_non_text = sniff;
  for (size_t i = 0; i < sniff; ++i) {
    if (IsNonText(static_cast<unsigned char>(text[i]))) {
      if (non_text++ == 0) first_non_text = i;
    }
  }
  if (non_text > 0 && non_text * 1000 > sniff * kMaxNonTextPerMille) {
    return refuse(first_non_text, std::to_string(non_text) + " control bytes in the first " +
                                      std::to_string(sniff) + " bytes, the first " +
                                      HexByte(static_cast<unsigned char>(text[first_non_text])));
  }
  return core::Status::Ok();
}

namespace {

class ObjParser {
 public:
  ObjParser(std::string_view text, const std::string& display_name, const LoadLimits& limits)
      : text_(text), name_(display_name), limits_(limits) {}

  core::StatusOr<MeshData> Run() {
    if (core::Status s = CheckObjText(text_, name_); !s.ok()) return s;
    Reserve();
    const char* p = text_.data();
    const char* const end = p + text_.size();
    size_t physical_line = 0;
    std::string joined;  // a logical line made of `\`-continued physical lines
    while (p < end) {
      const char* nl = static_cast<const char*>(std::memchr(p, '\n', end - p));
      const char* line_end = nl ? nl : end;
      std::string_view line = TrimRight(std::string_view(p, line_end - p));
      p = nl ? nl + 1 : end;
      line_ = ++physical_line;
      if (!line.empty() && line.back() == '\\') {
        joined.assign(line.substr(0, line.size() - 1));
        while (p < end) {
          nl = static_cast<const char*>(std::memchr(p, '\n', end - p));
          line_end = nl ? nl : end;
          std::string_view next = TrimRight(std::string_view(p, line_end - p));
          p = nl ? nl + 1 : end;
          ++physical_line;
          joined.push_back(' ');
          if (next.empty() || next.back() != '\\') {
            joined.append(next);
            break;
          }
          joined.append(next.substr(0, next.size() - 1));
        }
        line = joined;
      }
      if (core::Status s = ParseLine(line); !s.ok()) return s;
    }
    if (mesh_.indices.empty()) {
      const bool blank =
          std::all_of(text_.begin(), text_.end(), [](char c) { return IsSpace(c) || c == '\n'; });
      return core::InvalidArgument(name_ + ": no triangles" +
                                   (blank ? " (the file is empty)" : " (no f statements)"));
    }
    return std::move(mesh_);
  }

 private:
  core::Status Error(const std::string& what) const {
    return core::InvalidArgument(name_ + ":" + std::to_string(line_) + ": " + what);
  }

  // One cheap pass over line starts so the big arrays are allocated once.
  void Reserve() {
    size_t vertices = 0;
    size_t faces = 0;
    const char* p = text_.data();
    const char* const end = p + text_.size();
    while (p < end) {
      if (end - p >= 2 && IsSpace(p[1])) {
        vertices += p[0] == 'v';
        faces += p[0] == 'f';
      }
      const char* nl = static_cast<const char*>(std::memchr(p, '\n', end - p));
      p = nl ? nl + 1 : end;
    }
    mesh_.positions.reserve(3 * vertices);
    mesh_.indices.reserve(3 * std::min<size_t>(faces, limits_.max_triangles));
  }

  core::Status ParseLine(std::string_view line) {
    std::string_view rest = line;
    const std::string_view keyword = NextToken(rest);
    if (keyword.empty() || keyword.front() == '#') return core::Status::Ok();
    if (keyword == "v") return ParseVertex(rest);
    if (keyword == "f") return ParseFace(rest);
    if (keyword == "o") {
      object_ = std::string(TrimLeft(rest));
      names_changed_ = true;
      return core::Status::Ok();
    }
    if (keyword == "g") {
      groups_.clear();
      for (std::string_view g = NextToken(rest); !g.empty(); g = NextToken(rest)) {
        groups_.emplace_back(g);
      }
      names_changed_ = true;
      return core::Status::Ok();
    }
    if (keyword == "usemtl") {
      material_ = std::string(TrimLeft(rest));
      names_changed_ = true;
      return core::Status::Ok();
    }
    // vt, vn, vp, s, mtllib, l, p and the free-form statements carry no collision geometry.
    // A keyword with control or non-ASCII bytes is binary data, not an OBJ statement.
    for (char c : keyword) {
      const auto u = static_cast<unsigned char>(c);
      if (u >= 0x80 || IsNonText(u)) {
        return Error("binary data, not OBJ text (byte " + HexByte(u) + ")");
      }
    }
    return core::Status::Ok();
  }

  core::Status ParseVertex(std::string_view rest) {
    float xyz[3] = {0, 0, 0};
    int n = 0;
    for (std::string_view token = NextToken(rest); !token.empty() && token.front() != '#';
         token = NextToken(rest)) {
      float value = 0;
      switch (ParseFloat(token, &value)) {
        case NumberResult::kOk:
          break;
        case NumberResult::kBad:
          return Error("bad number '" + QuoteInput(token) + "' in a vertex");
        case NumberResult::kOutOfRange:
          return Error("vertex " + std::to_string(vertex_count() + 1) + " coordinate '" +
                       QuoteInput(token) + "' is beyond the float range (Inf)");
      }
      if (n < 3) xyz[n] = value;
      ++n;
    }
    if (n < 3) {
      return Error("vertex needs x y z, found " + std::to_string(n) + " number" +
                   (n == 1 ? "" : "s"));
    }
    for (int i = 0; i < 3; ++i) {
      if (!std::isfinite(xyz[i])) {
        return Error("vertex " + std::to_string(vertex_count() + 1) + " has " +
                     (std::isnan(xyz[i]) ? "a NaN " : "an Inf ") + "xyz"[i] + " coordinate");
      }
    }
    if (vertex_count() >= std::numeric_limits<uint32_t>::max()) {
      return core::ResourceExhausted(name_ + ":" + std::to_string(line_) +
                                     ": more than 2^32-1 vertices");
    }
    mesh_.positions.insert(mesh_.positions.end(), xyz, xyz + 3);
    return core::Status::Ok();
  }

  // A face vertex: `v`, `v/vt`, `v//vn` or `v/vt/vn`; only v is used, vt and vn are checked for
  // syntax. Negative indices count back from the last vertex defined so far.
  core::Status ParseFaceVertex(std::string_view token, uint32_t* index) {
    const char* first = token.data();
    const char* const last = first + token.size();
    auto parse_int = [&](const char*& p, int64_t* value) {
      if (p != last && *p == '+') ++p;
      auto [ptr, ec] = std::from_chars(p, last, *value);
      if (ec != std::errc()) return false;
      p = ptr;
      return true;
    };
    int64_t v = 0;
    const char* p = first;
    bool ok = parse_int(p, &v);
    for (int part = 0; ok && part < 2 && p != last; ++part) {
      if (*p != '/') {
        ok = false;
        break;
      }
      ++p;
      int64_t ignored = 0;
      if (p != last && *p != '/') ok = parse_int(p, &ignored);
    }
    if (!ok || p != last) return Error("bad vertex reference '" + QuoteInput(token) + "'");
    const int64_t count = static_cast<int64_t>(vertex_count());
    if (v == 0) return Error("vertex index 0 is invalid (OBJ indices start at 1)");
    const int64_t resolved = v > 0 ? v - 1 : count + v;
    if (resolved < 0 || resolved >= count) {
      return Error("vertex index " + std::to_string(v) + " is beyond " + std::to_string(count) +
                   " vertices");
    }
    *index = static_cast<uint32_t>(resolved);
    return core::Status::Ok();
  }

  core::Status ParseFace(std::string_view rest) {
    face_.clear();
    for (std::string_view token = NextToken(rest); !token.empty() && token.front() != '#';
         token = NextToken(rest)) {
      uint32_t index = 0;
      if (core::Status s = ParseFaceVertex(token, &index); !s.ok()) return s;
      face_.push_back(index);
    }
    if (face_.size() < 3) {
      return Error("face has " + std::to_string(face_.size()) +
                   " vertices, a polygon needs at least 3");
    }
    const size_t new_triangles = face_.size() - 2;
    if (mesh_.triangle_count() + new_triangles > limits_.max_triangles) {
      return core::ResourceExhausted(name_ + ":" + std::to_string(line_) + ": more than " +
                                     std::to_string(limits_.max_triangles) +
                                     " triangles (the limit)");
    }
    StartGroupIfNamesChanged();
    for (size_t i = 1; i + 1 < face_.size(); ++i) {  // fan around the first vertex
      mesh_.indices.push_back(face_[0]);
      mesh_.indices.push_back(face_[i]);
      mesh_.indices.push_back(face_[i + 1]);
    }
    mesh_.groups.back().triangle_count += static_cast<uint32_t>(new_triangles);
    return core::Status::Ok();
  }

  // Groups start at the first triangle after o/g/usemtl changed the names; restating the same
  // names (nav_test.obj repeats `g Generic` / `usemtl Default`) continues the current group.
  void StartGroupIfNamesChanged() {
    if (!names_changed_ && !mesh_.groups.empty()) return;
    names_changed_ = false;
    std::vector<std::string> names;
    if (!object_.empty()) names.push_back(object_);
    names.insert(names.end(), groups_.begin(), groups_.end());
    if (!material_.empty()) names.push_back(material_);
    if (!mesh_.groups.empty() && mesh_.groups.back().names == names) return;
    MeshGroup group;
    group.names = std::move(names);
    group.first_triangle = static_cast<uint32_t>(mesh_.triangle_count());
    mesh_.groups.push_back(std::move(group));
  }

  size_t vertex_count() const { return mesh_.positions.size() / 3; }

  std::string_view text_;
  const std::string& name_;
  const LoadLimits& limits_;
  size_t line_ = 0;  // 1-based line of the statement being parsed
  MeshData mesh_;
  std::vector<uint32_t> face_;  // the current polygon's vertex indices, reused
  std::string object_;
  std::vector<std::string> groups_;
  std::string material_;
  bool names_changed_ = true;
};

}  // namespace

core::StatusOr<MeshData> ParseObj(std::string_view text, const std::string& display_name,
                                  const LoadLimits& limits) {
  return ObjParser(text, display_name, limits).Run();
}

}  // namespace footfall::level

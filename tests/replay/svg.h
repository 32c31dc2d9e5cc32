// A minimal SVG writer for the replay's plots: elements appended as text, numbers with two
// decimals (pixels), nothing clever.
#pragma once

#include <fmt/format.h>

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace footfall::replay {

class Svg {
 public:
  Svg(float width_px, float height_px);

  void Rect(float x, float y, float w, float h, std::string_view fill,
            std::string_view stroke = "none", float stroke_width = 1.0f, float opacity = 1.0f);
  void Line(float x1, float y1, float x2, float y2, std::string_view stroke, float width = 1.0f,
            std::string_view dash = "", float opacity = 1.0f);
  // Points as x0 y0 x1 y1 ...
  void Polyline(const std::vector<float>& xy, std::string_view stroke, float width = 1.0f,
                float opacity = 1.0f, std::string_view dash = "");
  void Polygon(const std::vector<float>& xy, std::string_view fill, float opacity = 1.0f,
               std::string_view stroke = "none");
  void Circle(float x, float y, float r, std::string_view fill, std::string_view stroke = "none",
              float opacity = 1.0f, float stroke_width = 1.0f);
  // anchor: start, middle, end.
  void Text(float x, float y, std::string_view text, float size_px = 12.0f,
            std::string_view anchor = "start", std::string_view fill = "#222",
            std::string_view weight = "normal");
  // Raw element text (for groups and clips).
  void Raw(std::string_view text) { body_ += text; }

  std::string Finish() const;
  // Writes the file; false when it cannot be written.
  bool Write(const std::filesystem::path& path) const;

 private:
  float width_px_, height_px_;
  std::string body_;
};

// Escapes &, <, > and quotes for SVG text.
std::string XmlEscape(std::string_view text);

// Converts `svg` to a PNG beside it with rsvg-convert when it is on PATH. Returns the PNG path,
// or empty when no converter is installed or it failed.
std::filesystem::path ConvertToPng(const std::filesystem::path& svg);

}  // namespace footfall::replay

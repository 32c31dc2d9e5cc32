#include "tests/replay/svg.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>

extern char** environ;

namespace footfall::replay {

namespace {

constexpr const char* kFont = "DejaVu Sans, Helvetica, Arial, sans-serif";

std::string DashAttribute(std::string_view dash) {
  return dash.empty() ? std::string() : fmt::format(" stroke-dasharray=\"{}\"", dash);
}

std::string Points(const std::vector<float>& xy) {
  std::string points;
  points.reserve(xy.size() * 8);
  for (size_t i = 0; i + 1 < xy.size(); i += 2) {
    fmt::format_to(std::back_inserter(points), "{}{:.2f},{:.2f}", i == 0 ? "" : " ", xy[i],
                   xy[i + 1]);
  }
  return points;
}

std::filesystem::path FindOnPath(const std::string& name) {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return {};
  const std::string dirs = path;
  size_t begin = 0;
  while (begin <= dirs.size()) {
    const size_t end = std::min(dirs.find(':', begin), dirs.size());
    const std::filesystem::path candidate =
        std::filesystem::path(dirs.substr(begin, end - begin)) / name;
    if (end > begin && ::access(candidate.c_str(), X_OK) == 0) return candidate;
    begin = end + 1;
  }
  return {};
}

}  // namespace

Svg::Svg(float width_px, float height_px) : width_px_(width_px), height_px_(height_px) {}

void Svg::Rect(float x, float y, float w, float h, std::string_view fill, std::string_view stroke,
               float stroke_width, float opacity) {
  fmt::format_to(
      std::back_inserter(body_),
      "<rect x=\"{:.2f}\" y=\"{:.2f}\" width=\"{:.2f}\" height=\"{:.2f}\" fill=\"{}\" "
      "stroke=\"{}\" stroke-width=\"{:.2f}\" fill-opacity=\"{:.3f}\" stroke-opacity=\"{:.3f}\"/>\n",
      x, y, w, h, fill, stroke, stroke_width, opacity, opacity);
}

void Svg::Line(float x1, float y1, float x2, float y2, std::string_view stroke, float width,
               std::string_view dash, float opacity) {
  fmt::format_to(std::back_inserter(body_),
                 "<line x1=\"{:.2f}\" y1=\"{:.2f}\" x2=\"{:.2f}\" y2=\"{:.2f}\" stroke=\"{}\" "
                 "stroke-width=\"{:.2f}\" stroke-opacity=\"{:.3f}\"{}/>\n",
                 x1, y1, x2, y2, stroke, width, opacity, DashAttribute(dash));
}

void Svg::Polyline(const std::vector<float>& xy, std::string_view stroke, float width,
                   float opacity, std::string_view dash) {
  if (xy.size() < 4) return;
  fmt::format_to(std::back_inserter(body_),
                 "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{:.2f}\" "
                 "stroke-linejoin=\"round\" stroke-opacity=\"{:.3f}\"{}/>\n",
                 Points(xy), stroke, width, opacity, DashAttribute(dash));
}

void Svg::Polygon(const std::vector<float>& xy, std::string_view fill, float opacity,
                  std::string_view stroke) {
  if (xy.size() < 6) return;
  fmt::format_to(std::back_inserter(body_),
                 "<polygon points=\"{}\" fill=\"{}\" stroke=\"{}\" fill-opacity=\"{:.3f}\"/>\n",
                 Points(xy), fill, stroke, opacity);
}

void Svg::Circle(float x, float y, float r, std::string_view fill, std::string_view stroke,
                 float opacity, float stroke_width) {
  fmt::format_to(std::back_inserter(body_),
                 "<circle cx=\"{:.2f}\" cy=\"{:.2f}\" r=\"{:.2f}\" fill=\"{}\" stroke=\"{}\" "
                 "stroke-width=\"{:.2f}\" fill-opacity=\"{:.3f}\" stroke-opacity=\"{:.3f}\"/>\n",
                 x, y, r, fill, stroke, stroke_width, opacity, opacity);
}

void Svg::Text(float x, float y, std::string_view text, float size_px, std::string_view anchor,
               std::string_view fill, std::string_view weight) {
  fmt::format_to(std::back_inserter(body_),
                 "<text x=\"{:.2f}\" y=\"{:.2f}\" font-family=\"{}\" font-size=\"{:.1f}\" "
                 "text-anchor=\"{}\" fill=\"{}\" font-weight=\"{}\">{}</text>\n",
                 x, y, kFont, size_px, anchor, fill, weight, XmlEscape(text));
}

std::string Svg::Finish() const {
  return fmt::format(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<svg xmlns=\"http://www.w3.org/2000/svg\" xmlns:xlink=\"http://www.w3.org/1999/xlink\" "
      "width=\"{:.0f}\" height=\"{:.0f}\" "
      "viewBox=\"0 0 {:.0f} {:.0f}\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n{}"
      "</svg>\n",
      width_px_, height_px_, width_px_, height_px_, body_);
}

bool Svg::Write(const std::filesystem::path& path) const {
  std::ofstream out(path, std::ios::binary);
  out << Finish();
  return static_cast<bool>(out);
}

std::string XmlEscape(std::string_view text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::filesystem::path ConvertToPng(const std::filesystem::path& svg) {
  const std::filesystem::path tool = FindOnPath("rsvg-convert");
  if (tool.empty()) return {};
  std::filesystem::path png = svg;
  png.replace_extension(".png");
  std::vector<std::string> args = {tool.string(), "-o", png.string(), svg.string()};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return {};
  int status = 0;
  if (waitpid(pid, &status, 0) < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) return {};
  return png;
}

}  // namespace footfall::replay

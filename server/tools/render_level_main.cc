// footfall-render: draws a level (the embedded demo level by default, or a level file) as SVG,
// and as PNG through rsvg-convert when it is on PATH, by ray casting the same Embree scene the
// server queries. The README's picture is `footfall-render --out docs/demo_level.svg --png`.
#include <spawn.h>
#include <spdlog/spdlog.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "server/level/demo_level.h"
#include "server/level/embree_device.h"
#include "server/level/level.h"
#include "server/level/level_file.h"
#include "server/tools/svg_render.h"

extern char** environ;

namespace footfall::tools {
namespace {

namespace fs = std::filesystem;

// The first executable `name` on PATH, or empty.
fs::path FindOnPath(const std::string& name) {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return {};
  std::string dirs = path;
  size_t begin = 0;
  while (begin <= dirs.size()) {
    const size_t end = std::min(dirs.find(':', begin), dirs.size());
    const fs::path candidate = fs::path(dirs.substr(begin, end - begin)) / name;
    if (end > begin && ::access(candidate.c_str(), X_OK) == 0) return candidate;
    begin = end + 1;
  }
  return {};
}

// Runs `argv` (no shell, so paths need no quoting) and returns its exit code, or -1.
int Run(const std::vector<std::string>& argv) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, args[0], nullptr, nullptr, args.data(), environ) != 0) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) < 0 || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

// PATTERN=LAYER, as footfall.v1.LayerRule.
bool ParseRule(const std::string& text, level::LayerRule* rule) {
  const size_t eq = text.rfind('=');
  if (eq == std::string::npos || eq == 0) return false;
  try {
    const int layer = std::stoi(text.substr(eq + 1));
    if (layer < 0 || layer > 31) return false;
    rule->pattern = text.substr(0, eq);
    rule->layer = static_cast<uint32_t>(layer);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

int Main(int argc, char** argv) {
  CLI::App app{"footfall-render: draw a level as SVG (and PNG) by ray casting it through Embree"};
  std::string level_path;
  std::string out_path = "demo_level.svg";
  bool png = false;
  int width_px = 1400;
  float cell_m = 0.1f;
  std::vector<std::string> rule_texts;
  app.add_option("--level", level_path,
                 "level file (.obj, .gltf, .glb); default: the embedded demo level");
  app.add_option("--out", out_path, "SVG file to write")->capture_default_str();
  app.add_flag("--png", png, "also write FILE.png next to the SVG (needs rsvg-convert on PATH)");
  app.add_option("--width-px", width_px, "width of the picture in pixels")
      ->capture_default_str()
      ->check(CLI::Range(200, 10000));
  app.add_option("--cell-m", cell_m, "top view raster cell, meters")
      ->capture_default_str()
      ->check(CLI::Range(0.01f, 100.0f));
  app.add_option("--rule", rule_texts, "layer rule PATTERN=LAYER for a level file (repeatable)");
  CLI11_PARSE(app, argc, argv);

  std::vector<level::LayerRule> rules;
  for (const std::string& text : rule_texts) {
    level::LayerRule rule;
    if (!ParseRule(text, &rule)) {
      spdlog::error("--rule {}: expected PATTERN=LAYER with LAYER in 0..31", text);
      return 2;
    }
    rules.push_back(rule);
  }

  const auto start = std::chrono::steady_clock::now();
  level::MeshData mesh;
  std::string source = "demo";
  if (level_path.empty()) {
    mesh = level::BuildDemoLevel();
  } else {
    source = fs::path(level_path).filename().string();
    auto loaded = level::LoadLevelFile(level_path, source, level::LoadLimits{});
    if (!loaded.ok()) {
      spdlog::error("{}", loaded.status().message());
      return 1;
    }
    mesh = std::move(loaded).value();
  }
  const double parse_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();

  level::EmbreeDevice device;
  auto built = level::Level::Build(device, mesh, level::AssignLayers(mesh, rules), source, 1,
                                   source, parse_ms);
  if (!built.ok()) {
    spdlog::error("{}", built.status().message());
    return 1;
  }
  const level::Level& level = **built;
  const level::LevelInfo& info = level.info();
  spdlog::info("{}: {} triangles, {} bytes, built in {:.1f} ms", source, info.triangle_count,
               info.memory_bytes, info.build_ms);

  RenderOptions options =
      level_path.empty() ? DemoRenderOptions(level::DemoLayout()) : DefaultRenderOptions(info);
  options.width_px = width_px;
  options.top_cell_m = cell_m;
  const std::string svg = RenderLevelSvg(level, options);

  const fs::path out(out_path);
  if (out.has_parent_path()) fs::create_directories(out.parent_path());
  {
    std::ofstream file(out, std::ios::binary);
    file << svg;
    if (!file) {
      spdlog::error("{}: cannot write", out_path);
      return 1;
    }
  }
  spdlog::info("wrote {} ({} bytes)", out_path, svg.size());

  if (png) {
    const fs::path converter = FindOnPath("rsvg-convert");
    if (converter.empty()) {
      spdlog::warn("--png: rsvg-convert is not on PATH (Debian: librsvg2-bin); PNG skipped");
      return 0;
    }
    fs::path png_path = out;
    png_path.replace_extension(".png");
    if (Run({converter.string(), "--background-color=white", "-o", png_path.string(),
             out.string()}) != 0) {
      spdlog::error("rsvg-convert failed on {}", out_path);
      return 1;
    }
    spdlog::info("wrote {}", png_path.string());
  }
  return 0;
}

}  // namespace
}  // namespace footfall::tools

int main(int argc, char** argv) { return footfall::tools::Main(argc, argv); }

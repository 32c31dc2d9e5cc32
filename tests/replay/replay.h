// The replay: a clip placed on a level by walkers, every frame sent through the footfall client
// library to a real server on one stream per configuration, the corrections applied as an engine
// would, and the result measured (evaluation.h).
//
// Configurations (the settings each sends as the stream's sticky settings; every other setting
// is the server default, except the character's own dimensions and the level's layer masks,
// which every configuration sends: foot_height_m, toe_height_m, leg_length_m, the footprint
// (probe_heel_offset_m = the heel behind the ankle, probe_ball_offset_m = the toe tip ahead of
// it: the solver lays its probes out around the ankle), ik_layer_mask, body_layer_mask):
//   none                     the animation as captured, placed by the controller (no server)
//   ankle                    ALGORITHM_ANKLE, probe_count 1, foot_lock off, pelvis off
//   toes                     ALGORITHM_TOES,  probe_count 1, foot_lock off, pelvis off
//   toes+probes              ALGORITHM_TOES,  probe_count 5, foot_lock off, pelvis off
//   toes+probes+lock         ALGORITHM_TOES,  probe_count 5, foot_lock on,  pelvis off
//   toes+probes+lock+pelvis  ALGORITHM_TOES,  probe_count 5, foot_lock on,  pelvis on
// Contact sources: kDerived sends no contact weight (the server derives it), kCurve sends the
// clip's own contact curve (clip_contact.h).
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "footfall/client.h"
#include "server/core/status.h"
#include "server/level/embree_device.h"
#include "server/level/level.h"
#include "server/level/mesh_data.h"
#include "tests/replay/clip.h"
#include "tests/replay/clip_contact.h"
#include "tests/replay/evaluation.h"
#include "tests/replay/placement.h"

namespace footfall::replay {

enum class ContactSource : uint8_t { kDerived, kCurve };
const char* ContactSourceName(ContactSource source);  // "derived", "curve"

struct Configuration {
  std::string name;
  bool corrected = true;  // false: `none`, nothing is sent
  footfall::SolverSettings settings;
};

// The six configurations above, with the character's dimensions and the masks filled in.
std::vector<Configuration> StandardConfigurations(const FootClip& clip, uint32_t ik_layer_mask,
                                                  uint32_t body_layer_mask);

// A level as both the server and the evaluation see it (the same triangles and layers).
struct ReplayLevel {
  std::string name;  // "demo" or the file name
  level::MeshData mesh;
  std::vector<uint8_t> layers;  // per triangle
  std::shared_ptr<const level::Level> level;
};

// `path` empty: the embedded demo level (server/level/demo_level.h); "gen:NAME": a generated
// terrain (terrain_gen.h). Otherwise an .obj, .gltf or .glb file, its layers from `rules`
// (unmatched triangles on layer 0).
core::StatusOr<ReplayLevel> LoadReplayLevel(const level::EmbreeDevice& device,
                                            const std::filesystem::path& path,
                                            const std::vector<level::LayerRule>& rules);

struct ScenarioSpec {
  std::string name;                  // a file-name-safe id: "flat", "slope10", ...
  std::string title;                 // one line for the report
  std::filesystem::path level_path;  // empty: the demo level
  std::vector<level::LayerRule> layer_rules;
  uint32_t ik_layer_mask = core::kAllLayers;
  uint32_t body_layer_mask = core::kAllLayers;
  std::vector<PlacementOptions> walkers;  // one character each, all in the same frames
  // A teleport (sweep): from frame teleport_frame on (0: none) every walker plays the rest of the
  // clip as placed from `teleport_to` instead (the root and the feet jump there at once). The
  // evaluation's contact phases end at the cut.
  size_t teleport_frame = 0;
  PlacementOptions teleport_to;
  std::string notes;  // how the path was chosen, what to look at
};

struct ConfigurationResult {
  std::string name;
  ContactSource source = ContactSource::kDerived;
  Metrics metrics;
  std::vector<WalkerTrack> tracks;  // per walker
  double round_trip_ms_p50 = 0.0;   // through the client library, per frame
  double round_trip_ms_p99 = 0.0;
};

struct ScenarioResult {
  ScenarioSpec spec;
  std::shared_ptr<const level::Level> level;        // the evaluation's copy of the level
  std::vector<PlacedWalk> walks;                    // per walker
  std::vector<ConfigurationResult> configurations;  // derived first, then curve
  double seconds = 0.0;                             // wall time of the scenario
};

struct ReplayOptions {
  std::vector<ContactSource> sources = {ContactSource::kDerived, ContactSource::kCurve};
  std::vector<std::string> only;                  // configuration names to run; empty: all six
  std::chrono::milliseconds frame_timeout{5000};  // per Session::Correct
  // Send each frame no earlier than its clip time after the run's first (--serve: a person
  // watches the replay in the viewer); false: as fast as the server answers.
  bool realtime = false;
  // Called with one line of progress ("slope10: toes+probes (derived) 3/12").
  std::function<void(const std::string&)> progress;
};

// Replays one scenario through `client` (a connection to a running server): uploads the level,
// places the walkers, runs every configuration for every contact source, measures.
core::StatusOr<ScenarioResult> RunScenario(footfall::Client& client,
                                           const level::EmbreeDevice& device, const FootClip& clip,
                                           const ClipContacts& contacts, const ScenarioSpec& spec,
                                           const ReplayOptions& options);

// Uploads `level` to the server as `level_id` (replacing a level of that id).
core::Status UploadReplayLevel(footfall::Client& client, const ReplayLevel& level,
                               const std::string& level_id);

// RunScenario on a level already uploaded as `level_id` (spec.level_path is not read).
core::StatusOr<ScenarioResult> RunScenarioOn(footfall::Client& client, const ReplayLevel& level,
                                             const std::string& level_id, const FootClip& clip,
                                             const ClipContacts& contacts, const ScenarioSpec& spec,
                                             const ReplayOptions& options);

// The ground profile under a walker's path for the plots: heights (IK layers) along the heading
// line through the start, every `step_m`, from `from_m` to `to_m` (distance along the heading).
struct ProfileSample {
  float distance_m = 0.0f;
  float height_m = 0.0f;
  bool hit = false;
};
std::vector<ProfileSample> GroundProfile(const core::GroundQuery& level, uint32_t mask,
                                         const PlacedWalk& walk, float from_m, float to_m,
                                         float step_m);

}  // namespace footfall::replay

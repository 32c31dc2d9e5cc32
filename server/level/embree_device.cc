#include "server/level/embree_device.h"

#include <spdlog/spdlog.h>

#include <atomic>
#include <cstdlib>
#include <mutex>
#include <utility>
#include <vector>

namespace footfall::level {

namespace internal {

// Shared by the EmbreeDevice and every EmbreeScene made on it: the last owner releases the
// RTCDevice, so the memory monitor's user pointer (this object) outlives every scene.
struct EmbreeDeviceState {
  RTCDevice device = nullptr;
  std::atomic<int64_t> allocated_bytes{0};  // net bytes Embree holds, from the memory monitor

  std::mutex build_mutex;  // one measured build at a time

  // Guards `building` and `deferred`, and is held while a scene is released outside a build, so
  // a build cannot start in the middle of a release and count its frees.
  std::mutex release_mutex;
  bool building = false;
  std::vector<RTCScene> deferred;  // released when the running build ends

  ~EmbreeDeviceState() {
    for (RTCScene scene : deferred) rtcReleaseScene(scene);
    if (device != nullptr) {
      rtcSetDeviceMemoryMonitorFunction(device, nullptr, nullptr);
      rtcSetDeviceErrorFunction(device, nullptr, nullptr);
      rtcReleaseDevice(device);
    }
  }

  void ReleaseScene(RTCScene scene) {
    std::lock_guard lock(release_mutex);
    if (building) {
      deferred.push_back(scene);
    } else {
      rtcReleaseScene(scene);
    }
  }
};

}  // namespace internal

namespace {

const char* ErrorName(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE:
      return "none";
    case RTC_ERROR_UNKNOWN:
      return "unknown";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION:
      return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "unsupported CPU";
    case RTC_ERROR_CANCELLED:
      return "cancelled";
  }
  return "?";
}

void LogEmbreeError(void* /*user_ptr*/, RTCError code, const char* message) {
  spdlog::error("embree: {}: {}", ErrorName(code), message != nullptr ? message : "");
}

// Called by Embree before each allocation (bytes > 0, post = false) and after each free
// (bytes < 0, post = true); possibly from many build threads at once. Never refuses.
bool CountEmbreeMemory(void* user_ptr, ssize_t bytes, bool /*post*/) {
  auto* state = static_cast<internal::EmbreeDeviceState*>(user_ptr);
  state->allocated_bytes.fetch_add(static_cast<int64_t>(bytes), std::memory_order_relaxed);
  return true;
}

}  // namespace

EmbreeScene::~EmbreeScene() { Reset(); }

EmbreeScene::EmbreeScene(EmbreeScene&& other) noexcept
    : scene_(std::exchange(other.scene_, nullptr)), state_(std::move(other.state_)) {}

EmbreeScene& EmbreeScene::operator=(EmbreeScene&& other) noexcept {
  if (this != &other) {
    Reset();
    scene_ = std::exchange(other.scene_, nullptr);
    state_ = std::move(other.state_);
  }
  return *this;
}

void EmbreeScene::Reset() {
  if (scene_ != nullptr) state_->ReleaseScene(scene_);
  scene_ = nullptr;
  state_.reset();
}

EmbreeDevice::EmbreeDevice(const std::string& config)
    : state_(std::make_shared<internal::EmbreeDeviceState>()) {
  state_->device = rtcNewDevice(config.empty() ? nullptr : config.c_str());
  if (state_->device == nullptr) {
    spdlog::critical("embree: cannot create a device (config \"{}\"): {}", config,
                     ErrorName(rtcGetDeviceError(nullptr)));
    std::abort();
  }
  rtcSetDeviceErrorFunction(state_->device, &LogEmbreeError, nullptr);
  rtcSetDeviceMemoryMonitorFunction(state_->device, &CountEmbreeMemory, state_.get());
}

EmbreeDevice::~EmbreeDevice() = default;
EmbreeDevice::EmbreeDevice(EmbreeDevice&& other) noexcept = default;
EmbreeDevice& EmbreeDevice::operator=(EmbreeDevice&& other) noexcept = default;

RTCDevice EmbreeDevice::get() const { return state_ != nullptr ? state_->device : nullptr; }

int64_t EmbreeDevice::allocated_bytes() const {
  return state_->allocated_bytes.load(std::memory_order_relaxed);
}

EmbreeScene EmbreeDevice::NewScene(int flags) const {
  EmbreeScene scene;
  scene.scene_ = rtcNewScene(state_->device);
  if (scene.scene_ == nullptr) return scene;
  scene.state_ = state_;
  rtcSetSceneFlags(scene.scene_, static_cast<RTCSceneFlags>(flags));
  return scene;
}

int64_t EmbreeDevice::MeasureBuild(const std::function<void()>& build) const {
  std::lock_guard build_lock(state_->build_mutex);
  // Ends the window even when `build` throws (std::bad_alloc), then releases what was deferred.
  struct Window {
    internal::EmbreeDeviceState& state;
    explicit Window(internal::EmbreeDeviceState& s) : state(s) {
      std::lock_guard lock(state.release_mutex);
      state.building = true;
    }
    ~Window() {
      std::vector<RTCScene> deferred;
      {
        std::lock_guard lock(state.release_mutex);
        state.building = false;
        deferred.swap(state.deferred);
      }
      for (RTCScene scene : deferred) state.ReleaseScene(scene);
    }
  };
  int64_t before = 0;
  int64_t after = 0;
  {
    Window window(*state_);
    before = allocated_bytes();
    build();
    after = allocated_bytes();
  }
  return after - before;
}

}  // namespace footfall::level

// EmbreeDevice: RAII owner of one RTCDevice, and EmbreeScene, the RAII owner of one RTCScene made
// on it. The device installs on construction an error callback that logs every Embree error
// through spdlog (Embree otherwise fails silently) and a memory monitor that counts the bytes
// Embree holds, so a Level can report the memory its build really took. Both types are move-only.
// One device per process is enough. The device's shared state (the RTCDevice reference, the
// counter) lives until the last EmbreeScene made on it is gone, so a Level may outlive the
// EmbreeDevice object that built it.
#pragma once

#include <embree3/rtcore.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

namespace footfall::level {

namespace internal {
struct EmbreeDeviceState;  // defined in embree_device.cc
}  // namespace internal

// Owns one RTCScene. Releasing is deferred while a build on the same device is being measured
// (EmbreeDevice::MeasureBuild), so that the freed bytes of an old level do not count against the
// new one; it never blocks on that build. Thread-safe to destroy from any thread.
class EmbreeScene {
 public:
  EmbreeScene() = default;
  ~EmbreeScene();
  EmbreeScene(EmbreeScene&& other) noexcept;
  EmbreeScene& operator=(EmbreeScene&& other) noexcept;
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  RTCScene get() const { return scene_; }
  explicit operator bool() const { return scene_ != nullptr; }

 private:
  friend class EmbreeDevice;
  void Reset();

  RTCScene scene_ = nullptr;
  std::shared_ptr<internal::EmbreeDeviceState> state_;
};

class EmbreeDevice {
 public:
  // `config` is Embree's device configuration string ("" = defaults; e.g. "threads=2").
  // Aborts the process if Embree cannot create a device (no usable CPU features).
  explicit EmbreeDevice(const std::string& config = "");
  ~EmbreeDevice();
  EmbreeDevice(EmbreeDevice&& other) noexcept;
  EmbreeDevice& operator=(EmbreeDevice&& other) noexcept;
  EmbreeDevice(const EmbreeDevice&) = delete;
  EmbreeDevice& operator=(const EmbreeDevice&) = delete;

  // nullptr only after a move.
  RTCDevice get() const;

  // Bytes Embree holds on this device right now (geometry buffers, BVHs, build scratch), as
  // reported by its memory monitor; every scene on the device counts.
  int64_t allocated_bytes() const;

  // A new, empty scene with `flags` (RTCSceneFlags), or an empty EmbreeScene when Embree fails
  // (the error is logged).
  EmbreeScene NewScene(int flags) const;

  // Runs `build` (which creates buffers and geometries and commits scenes on this device) and
  // returns the net bytes Embree allocated while it ran. Measured builds on one device run one at
  // a time (callers queue); scenes released meanwhile are released once `build` returns, so the
  // number is this build's alone. Queries never allocate, so they do not disturb it. `build` must
  // not call MeasureBuild (or Level::Build) on the same device: it would wait for itself.
  int64_t MeasureBuild(const std::function<void()>& build) const;

 private:
  std::shared_ptr<internal::EmbreeDeviceState> state_;
};

}  // namespace footfall::level

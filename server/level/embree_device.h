// EmbreeDevice: RAII owner of one RTCDevice. Installs an error callback on construction that
// logs every Embree error (Embree otherwise fails silently). Move-only. One per process is
// enough; Levels keep the device alive through their scenes' reference counts.
#pragma once

#include <embree3/rtcore.h>

#include <string>

namespace footfall::level {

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

  RTCDevice get() const { return device_; }

 private:
  RTCDevice device_ = nullptr;
};

}  // namespace footfall::level

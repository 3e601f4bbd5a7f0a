#pragma once
// The camera pair. Backends: "replay:DIR" (a scene folder's load/ pair, with
// injectable faults) and, in a build with libcamera, "libcamera:ID0,ID1"
// (libcamera_camera.cpp; elsewhere make_camera says the build has none).
#include <cstdint>
#include <memory>
#include <string>

#include "sw/core/image/plane.hpp"
#include "sw/hal/clock.hpp"

namespace sw::hal {

struct Frame {
  core::Gray8 image;
  std::int64_t timestamp_ns = 0;  // sensor timestamp (CLOCK_MONOTONIC domain)
  std::uint64_t sequence = 0;     // the sensor's frame counter
};

struct FramePair {
  Frame left, right;
};

enum class CaptureResult { kOk, kTimeout, kFailed };

class CameraPair {
 public:
  virtual ~CameraPair() = default;
  // Both cameras wait for the external trigger; called before the pulse.
  virtual bool arm() = 0;
  // The frames exposed by the last trigger pulse, within timeout_ns.
  virtual CaptureResult wait_pair(std::int64_t timeout_ns, FramePair& out) = 0;
  [[nodiscard]] virtual std::string describe() const = 0;
};

// "replay:DIR". Returns nullptr and sets `error` for a bad spec.
[[nodiscard]] std::unique_ptr<CameraPair> make_camera(const std::string& spec, Clock& clock, std::string& error);

}  // namespace sw::hal

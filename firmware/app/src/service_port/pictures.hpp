#pragma once
// The pictures of the last measurement, kept for the service port's image
// transfer (calibration checks, diagnostics) and encoded as PNG in memory on
// request. The kinds are declared in protocol.json.
#include <string>

#include "appliance/measurer.hpp"
#include "service_decl.hpp"
#include "sw/core/image/plane.hpp"

namespace sw::app {

struct Pictures {
  core::Gray8 raw_left, raw_right;
  Measurement m;
};

// The PNG of one picture of the measurement; empty for a kind that is not
// of a measurement (those of the capture message).
[[nodiscard]] std::string encode_picture(const Pictures& p, service::decl::ImageKind kind);

}  // namespace sw::app

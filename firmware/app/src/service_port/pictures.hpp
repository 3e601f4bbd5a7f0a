#pragma once
// The pictures of the last measurement, kept for the service port's image
// transfer (calibration checks, diagnostics) and encoded as PNG on request.
#include <string>

#include "appliance/measurer.hpp"
#include "sw/core/image/plane.hpp"

namespace sw::app {

struct Pictures {
  core::Gray8 raw_left, raw_right;
  Measurement m;
};

// kind: 0 raw left, 1 raw right, 2 rectified left, 3 rectified right,
// 4 disparity (8-bit, scaled over its range, 0 = unknown), 5 height map
// (8-bit, 0 .. max height, 0 = unknown). `tmp_dir` holds the file libpng
// writes. Empty for an unknown kind.
[[nodiscard]] std::string encode_gray_png(const core::Gray8& g, const std::string& tmp_dir);
[[nodiscard]] std::string encode_picture(const Pictures& p, int kind, const std::string& tmp_dir);

}  // namespace sw::app

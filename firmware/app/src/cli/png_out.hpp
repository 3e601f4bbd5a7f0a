#pragma once
// Colour pictures for people (debug output) through core's libpng writer:
// the box has no OpenCV imgcodecs.
#include <opencv2/core.hpp>

#include <string>

#include "sw/core/image/plane.hpp"

namespace sw::app {
// 8-bit BGR (OpenCV's order) to an RGB PNG.
void write_bgr_png(const std::string& path, const cv::Mat& bgr);
// A float map in an OpenCV colour map (cv::COLORMAP_*), lo..hi over its 256
// colours, unknown (not finite) black: the one colouring of disparity and
// height maps.
[[nodiscard]] cv::Mat coloured(const core::Plane<float>& v, double lo, double hi, int colour_map);
}  // namespace sw::app

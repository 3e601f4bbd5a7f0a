#pragma once
// Colour pictures for people (debug output) through core's libpng writer:
// the box has no OpenCV imgcodecs.
#include <opencv2/core.hpp>

#include <string>

namespace sw::app {
// 8-bit BGR (OpenCV's order) to an RGB PNG.
void write_bgr_png(const std::string& path, const cv::Mat& bgr);
}  // namespace sw::app

#include "cli/png_out.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "sw/core/image/png_io.hpp"

namespace sw::app {

void write_bgr_png(const std::string& path, const cv::Mat& bgr) {
  core::Plane<std::uint8_t> rgb(bgr.cols * 3, bgr.rows);
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x) {
      const auto p = bgr.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) rgb.at(3 * x + c, y) = p[2 - c];
    }
  core::write_png_rgb(path, rgb, bgr.cols);
}

cv::Mat coloured(const core::Plane<float>& v, double lo, double hi, int colour_map) {
  const double span = std::max(hi - lo, 1e-9);
  cv::Mat grey(v.height(), v.width(), CV_8U), colour;
  for (int y = 0; y < v.height(); ++y)
    for (int x = 0; x < v.width(); ++x)
      grey.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(255.0 * (v.at(x, y) - lo) / span);
  cv::applyColorMap(grey, colour, colour_map);
  for (int y = 0; y < v.height(); ++y)
    for (int x = 0; x < v.width(); ++x)
      if (!std::isfinite(v.at(x, y))) colour.at<cv::Vec3b>(y, x) = cv::Vec3b(0, 0, 0);
  return colour;
}

}  // namespace sw::app

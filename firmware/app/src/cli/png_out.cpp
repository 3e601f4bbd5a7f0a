#include "cli/png_out.hpp"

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

}  // namespace sw::app

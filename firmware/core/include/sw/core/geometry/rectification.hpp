#pragma once
// Stereo rectification without OpenCV's calib3d (absent on the box, see
// README): Bouguet's algorithm, the one cv::stereoRectify implements with
// CALIB_ZERO_DISPARITY, and the undistort-rectify maps of
// cv::initUndistortRectifyMap, written with Eigen; tests compare both with
// OpenCV's calib3d on the host.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "sw/core/geometry/calibration.hpp"
#include "sw/core/image/plane.hpp"

namespace sw::core {

struct Rectification {
  int width = 0, height = 0;         // rectified size (= raw size)
  Eigen::Matrix3d R1, R2;            // rotations raw camera -> rectified camera
  double f = 0, cx = 0, cy = 0;      // common intrinsics of the rectified pair
  double baseline = 0;               // metres, > 0: x_right = x_left - f * B / Z
};

[[nodiscard]] Rectification rectify(const StereoCalibration& calib);

// Precomputed bilinear lookup, made once per calibration and applied per
// frame: for each rectified pixel, the raw pixel offset of its top-left
// neighbour and 8-bit weights, or -1 where it falls outside the raw frame.
struct RemapTable {
  int width = 0, height = 0;
  int src_width = 0, src_height = 0;
  std::vector<std::int32_t> offset;  // y0 * src_width + x0, or -1
  std::vector<std::uint8_t> fx, fy;  // fractional parts in 1/256
};

// camera 0 = left, 1 = right
[[nodiscard]] RemapTable make_remap(const StereoCalibration& calib, const Rectification& rect, int camera);

// Integer bilinear interpolation (identical bits on every architecture);
// pixels outside the raw frame are 0 and, if `outside` is given, marked 1.
[[nodiscard]] Gray8 remap(const Gray8& raw, const RemapTable& table, Gray8* outside = nullptr);

}  // namespace sw::core

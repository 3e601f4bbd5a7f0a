#pragma once
// Stereo calibration as FORMATS.md defines it (calib.yml, OpenCV FileStorage):
// X2 = R X1 + T, T in metres, distortion k1 k2 p1 p2 k3.
#include <Eigen/Core>
#include <string>

namespace sw::core {

struct CameraModel {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 5, 1> D = Eigen::Matrix<double, 5, 1>::Zero();
};

struct StereoCalibration {
  int width = 0, height = 0;  // raw frame size
  CameraModel left, right;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d T = Eigen::Vector3d::Zero();
  // Optional (FORMATS.md): standard deviations the calibration tool
  // propagated to the rectified focal length and the baseline; 0 when the
  // file does not state them.
  double f_rect_std_px = 0, baseline_std_m = 0;
};

// Throws Error(kIo) when the file cannot be read, Error(kFormat) naming the
// missing or malformed key otherwise.
[[nodiscard]] StereoCalibration read_calibration(const std::string& path);

// Pinhole projection with OpenCV's distortion model: normalised (x, y) ->
// distorted normalised coordinates.
Eigen::Vector2d distort(const Eigen::Matrix<double, 5, 1>& D, const Eigen::Vector2d& xy);

}  // namespace sw::core

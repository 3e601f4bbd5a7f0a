#include "sw/core/geometry/calibration.hpp"

#include <opencv2/core.hpp>

#include <cmath>
#include <utility>

#include "sw/core/error.hpp"

namespace sw::core {
namespace {

cv::Mat read_mat(const cv::FileStorage& fs, const std::string& path, const char* key, int rows, int cols) {
  cv::Mat m;
  fs[key] >> m;
  if (m.empty()) throw Error(ErrorCode::kFormat, path + ": missing key '" + key + "'");
  if (static_cast<int>(m.total()) != rows * cols)
    throw Error(ErrorCode::kFormat, path + ": '" + key + "' must have " + std::to_string(rows * cols) + " elements");
  m.convertTo(m, CV_64F);
  return m.reshape(1, rows);
}

}  // namespace

StereoCalibration read_calibration(const std::string& path) {
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ)) throw Error(ErrorCode::kIo, "cannot read calibration " + path);
  } catch (const cv::Exception& e) {
    throw Error(ErrorCode::kFormat, path + ": not a readable calibration file (" + e.msg + ")");
  }
  StereoCalibration c;
  try {
    c.width = static_cast<int>(fs["image_width"]);
    c.height = static_cast<int>(fs["image_height"]);
    if (c.width <= 0 || c.height <= 0) throw Error(ErrorCode::kFormat, path + ": image_width/image_height missing or not positive");
    const auto K1 = read_mat(fs, path, "K1", 3, 3), K2 = read_mat(fs, path, "K2", 3, 3);
    const auto D1 = read_mat(fs, path, "D1", 1, 5), D2 = read_mat(fs, path, "D2", 1, 5);
    const auto R = read_mat(fs, path, "R", 3, 3), T = read_mat(fs, path, "T", 3, 1);
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) {
        c.left.K(r, k) = K1.at<double>(r, k);
        c.right.K(r, k) = K2.at<double>(r, k);
        c.R(r, k) = R.at<double>(r, k);
      }
    for (int k = 0; k < 5; ++k) {
      c.left.D(k) = D1.at<double>(0, k);
      c.right.D(k) = D2.at<double>(0, k);
    }
    for (int k = 0; k < 3; ++k) c.T(k) = T.at<double>(k, 0);
    for (auto [key, out] : {std::pair{"f_rect_std_px", &c.f_rect_std_px}, std::pair{"baseline_std_m", &c.baseline_std_m}}) {
      const cv::FileNode n = fs[key];
      if (n.empty()) continue;
      if (!n.isReal() && !n.isInt()) throw Error(ErrorCode::kFormat, path + ": '" + key + "' must be a number");
      *out = static_cast<double>(n);
      if (!(*out >= 0) || !std::isfinite(*out)) throw Error(ErrorCode::kFormat, path + ": '" + key + "' must be >= 0");
    }
  } catch (const cv::Exception& e) {
    throw Error(ErrorCode::kFormat, path + ": " + e.msg);
  }
  if (c.T.norm() <= 0 || c.T.norm() > 10) throw Error(ErrorCode::kFormat, path + ": T must be a baseline in metres (0 < |T| <= 10)");
  return c;
}

Eigen::Vector2d distort(const Eigen::Matrix<double, 5, 1>& D, const Eigen::Vector2d& xy) {
  const double x = xy.x(), y = xy.y();
  const double r2 = x * x + y * y;
  const double radial = 1 + D(0) * r2 + D(1) * r2 * r2 + D(4) * r2 * r2 * r2;
  return {x * radial + 2 * D(2) * x * y + D(3) * (r2 + 2 * x * x),
          y * radial + D(2) * (r2 + 2 * y * y) + 2 * D(3) * x * y};
}

}  // namespace sw::core

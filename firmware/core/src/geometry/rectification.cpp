#include "sw/core/geometry/rectification.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "sw/core/error.hpp"

namespace sw::core {
namespace {

Eigen::Matrix3d rodrigues(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

Eigen::Vector3d rodrigues(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// Undistorts a raw pixel to a normalised ray (x, y, 1) by fixed-point
// iteration, as cv::undistortPoints does.
Eigen::Vector2d undistort_normalised(const CameraModel& cam, const Eigen::Vector2d& px) {
  const Eigen::Vector2d xd((px.x() - cam.K(0, 2)) / cam.K(0, 0), (px.y() - cam.K(1, 2)) / cam.K(1, 1));
  Eigen::Vector2d x = xd;
  for (int it = 0; it < 20; ++it) x += xd - distort(cam.D, x);
  return x;
}

}  // namespace

Rectification rectify(const StereoCalibration& c) {
  Rectification r;
  r.width = c.width;
  r.height = c.height;
  // Bouguet: rotate each camera half way, then align the baseline with x.
  const Eigen::Matrix3d r_r = rodrigues(Eigen::Vector3d(-0.5 * rodrigues(c.R)));
  const Eigen::Vector3d t = r_r * c.T;
  const int idx = std::fabs(t(0)) > std::fabs(t(1)) ? 0 : 1;
  if (idx != 0) throw Error(ErrorCode::kInvalidArgument, "calibration: the baseline is vertical; the box needs a horizontal rig");
  Eigen::Vector3d uu = Eigen::Vector3d::Zero();
  uu(idx) = t(idx) > 0 ? 1 : -1;
  Eigen::Vector3d ww = t.cross(uu);
  const double nw = ww.norm();
  if (nw > 0) ww *= std::acos(std::fabs(t(idx)) / t.norm()) / nw;
  const Eigen::Matrix3d wR = rodrigues(ww);
  r.R1 = wR * r_r.transpose();
  r.R2 = wR * r_r;
  const Eigen::Vector3d t_new = r.R2 * c.T;
  r.baseline = std::fabs(t_new(0));
  if (t_new(0) >= 0)
    throw Error(ErrorCode::kInvalidArgument, "calibration: the right camera is not to the right of the left one (T_x must be < 0)");

  // Common focal length: the smaller of the two (OpenCV's choice, so no
  // raw pixel is stretched), shrunk for barrel distortion as OpenCV does.
  double f = 1e300;
  for (const CameraModel* cam : {&c.left, &c.right}) {
    double fc = cam->K(1, 1);
    const double k1 = cam->D(0);
    if (k1 < 0) fc *= 1 + k1 * (static_cast<double>(c.width) * c.width + static_cast<double>(c.height) * c.height) / (4 * fc * fc);
    f = std::min(f, fc);
  }
  r.f = f;
  // Common principal point: the mean of where the raw image centres land.
  double sx = 0, sy = 0;
  for (int k = 0; k < 2; ++k) {
    const CameraModel& cam = k == 0 ? c.left : c.right;
    const Eigen::Matrix3d& Rk = k == 0 ? r.R1 : r.R2;
    const Eigen::Vector2d n = undistort_normalised(cam, {0.5 * (c.width - 1), 0.5 * (c.height - 1)});
    const Eigen::Vector3d ray = Rk * Eigen::Vector3d(n.x(), n.y(), 1.0);
    sx += f * ray.x() / ray.z();
    sy += f * ray.y() / ray.z();
  }
  r.cx = 0.5 * (c.width - 1) - 0.5 * sx;
  r.cy = 0.5 * (c.height - 1) - 0.5 * sy;
  return r;
}

RemapTable make_remap(const StereoCalibration& c, const Rectification& r, int camera) {
  const CameraModel& cam = camera == 0 ? c.left : c.right;
  const Eigen::Matrix3d Rt = (camera == 0 ? r.R1 : r.R2).transpose();
  RemapTable t;
  t.width = r.width;
  t.height = r.height;
  t.src_width = c.width;
  t.src_height = c.height;
  const std::size_t n = static_cast<std::size_t>(r.width) * r.height;
  t.offset.resize(n);
  t.fx.resize(n);
  t.fy.resize(n);
  // Plain doubles rather than Eigen per pixel: the map of a 1.6 MP camera
  // took 35 ms that way. Same operations in a fixed order on every
  // architecture (no fused multiply-add).
  const double k1 = cam.D(0), k2 = cam.D(1), p1 = cam.D(2), p2 = cam.D(3), k3 = cam.D(4);
  const double fx = cam.K(0, 0), skew = cam.K(0, 1), cx = cam.K(0, 2), fy = cam.K(1, 1), cy = cam.K(1, 2);
  // floor(w + 0.5), inline: std::lround and std::floor are library calls
  // on baseline x86-64
  auto round_half_up = [](double w) {
    long q = static_cast<long>(w);
    if (static_cast<double>(q) > w) --q;  // truncation went up: floor
    return q;
  };
  for (int v = 0; v < r.height; ++v) {
    const double yn = (v - r.cy) / r.f;
    // ray = Rt (xn, yn, 1): the parts that do not change along the row
    const double bx = Rt(0, 1) * yn + Rt(0, 2), by = Rt(1, 1) * yn + Rt(1, 2), bz = Rt(2, 1) * yn + Rt(2, 2);
    for (int u = 0; u < r.width; ++u) {
      const double xn = (u - r.cx) / r.f;
      const double rx = Rt(0, 0) * xn + bx, ry = Rt(1, 0) * xn + by, rz = Rt(2, 0) * xn + bz;
      const std::size_t i = static_cast<std::size_t>(v) * r.width + u;
      t.offset[i] = -1;
      if (rz <= 0) continue;
      const double a = rx / rz, b = ry / rz;
      const double r2 = a * a + b * b;
      const double radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2;
      const double dx = a * radial + 2 * p1 * a * b + p2 * (r2 + 2 * a * a);
      const double dy = b * radial + p1 * (r2 + 2 * b * b) + 2 * p2 * a * b;
      const double x = fx * dx + skew * dy + cx;
      const double y = fy * dy + cy;
      // 1/256-pixel fixed point: the map is made once, so its rounding is
      // the only place floating point touches the per-frame path.
      const long xi = round_half_up(x * 256.0 + 0.5), yi = round_half_up(y * 256.0 + 0.5);
      const long x0 = xi >> 8, y0 = yi >> 8;
      if (x0 < 0 || y0 < 0 || x0 >= c.width - 1 || y0 >= c.height - 1) continue;
      t.offset[i] = static_cast<std::int32_t>(y0 * c.width + x0);
      t.fx[i] = static_cast<std::uint8_t>(xi & 255);
      t.fy[i] = static_cast<std::uint8_t>(yi & 255);
    }
  }
  return t;
}

Gray8 remap(const Gray8& raw, const RemapTable& t, Gray8* outside) {
  if (raw.width() != t.src_width || raw.height() != t.src_height)
    throw Error(ErrorCode::kSizeMismatch, "frame is " + std::to_string(raw.width()) + "x" + std::to_string(raw.height()) +
                                              ", the calibration expects " + std::to_string(t.src_width) + "x" +
                                              std::to_string(t.src_height));
  Gray8 out(t.width, t.height);
  if (outside) outside->reset(t.width, t.height);
  const std::size_t stride = raw.stride();
  const std::uint8_t* base = raw.row(0);
  for (int v = 0; v < t.height; ++v) {
    std::uint8_t* o = out.row(v);
    std::uint8_t* m = outside ? outside->row(v) : nullptr;
    for (int u = 0; u < t.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * t.width + u;
      const std::int32_t off = t.offset[i];
      if (off < 0) {
        o[u] = 0;
        if (m) m[u] = 1;
        continue;
      }
      const std::size_t y0 = static_cast<std::size_t>(off) / static_cast<std::size_t>(t.src_width);
      const std::size_t x0 = static_cast<std::size_t>(off) % static_cast<std::size_t>(t.src_width);
      const std::uint8_t* p = base + y0 * stride + x0;
      const unsigned fx = t.fx[i], fy = t.fy[i];
      const unsigned top = p[0] * (256 - fx) + p[1] * fx;
      const unsigned bot = p[stride] * (256 - fx) + p[stride + 1] * fx;
      o[u] = static_cast<std::uint8_t>((top * (256 - fy) + bot * fy + 32768) >> 16);
      if (m) m[u] = 0;
    }
  }
  return out;
}

}  // namespace sw::core

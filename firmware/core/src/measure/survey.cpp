#include "sw/core/measure/survey.hpp"

#include <Eigen/Dense>
#include <cmath>

#include "sw/core/error.hpp"

namespace sw::core {

std::vector<Eigen::Vector3d> points_of(const Rectification& rect, const Disparity& d, const Gray8* mask,
                                       std::vector<Eigen::Vector2i>* pixel, int step) {
  const double fb = rect.f * rect.baseline;
  std::vector<Eigen::Vector3d> out;
  for (int y = 0; y < d.height(); y += step)
    for (int x = 0; x < d.width(); x += step) {
      const float v = d.at(x, y);
      if (!std::isfinite(v) || v <= 0 || (mask && !mask->empty() && !mask->at(x, y))) continue;
      const double z = fb / v;
      out.emplace_back((x - rect.cx) / rect.f * z, (y - rect.cy) / rect.f * z, z);
      if (pixel) pixel->emplace_back(x, y);
    }
  return out;
}

TareSurvey survey_tare(const Rectification& rect, const Disparity& tare, const PlaneFitParams& p, double roi_fraction) {
  std::vector<Eigen::Vector2i> pix;
  const auto pts = points_of(rect, tare, nullptr, &pix, 2);
  TareSurvey s;
  if (!fit_plane(pts, pix, p, s.floor)) throw Error(ErrorCode::kNoTexture, "no reference plane in the tare");
  s.camera_height_m = s.floor.distance_to_camera();
  s.tilt_deg = std::acos(std::clamp(-s.floor.n.z(), -1.0, 1.0)) * 180.0 / M_PI;
  s.coverage = static_cast<double>(pts.size()) / (0.25 * tare.width() * tare.height() * roi_fraction);
  s.coverage = std::min(1.0, s.coverage);
  return s;
}

SphereFit fit_sphere(const std::vector<Eigen::Vector3d>& pts) {
  if (pts.size() < 10) throw Error(ErrorCode::kInvalidArgument, "a sphere fit needs at least 10 points");
  // |X|^2 + D.X + F = 0 is linear in (D, F).
  Eigen::MatrixXd A(static_cast<Eigen::Index>(pts.size()), 4);
  Eigen::VectorXd b(static_cast<Eigen::Index>(pts.size()));
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    A.row(k) << pts[i].x(), pts[i].y(), pts[i].z(), 1.0;
    b(k) = -pts[i].squaredNorm();
  }
  const Eigen::Vector4d s = A.colPivHouseholderQr().solve(b);
  SphereFit f;
  f.centre = -0.5 * s.head<3>();
  const double r2 = f.centre.squaredNorm() - s(3);
  if (!(r2 > 0)) throw Error(ErrorCode::kInvalidArgument, "the points do not lie on a sphere");
  f.radius_m = std::sqrt(r2);
  // Gauss-Newton on the geometric residuals |X - c| - r (the algebraic fit
  // weights far points more).
  for (int it = 0; it < 20; ++it) {
    Eigen::Matrix4d JtJ = Eigen::Matrix4d::Zero();
    Eigen::Vector4d Jtr = Eigen::Vector4d::Zero();
    for (const auto& X : pts) {
      const Eigen::Vector3d d = X - f.centre;
      const double n = d.norm();
      if (n < 1e-12) continue;
      Eigen::Vector4d J;
      J << -d / n, -1.0;
      const double r = n - f.radius_m;
      JtJ += J * J.transpose();
      Jtr += J * r;
    }
    const Eigen::Vector4d step = JtJ.ldlt().solve(-Jtr);
    f.centre += step.head<3>();
    f.radius_m += step(3);
    if (step.norm() < 1e-10) break;
  }
  double ss = 0;
  for (const auto& X : pts) ss += std::pow((X - f.centre).norm() - f.radius_m, 2);
  f.rms_m = std::sqrt(ss / static_cast<double>(pts.size()));
  f.points = static_cast<int>(pts.size());
  return f;
}

}  // namespace sw::core

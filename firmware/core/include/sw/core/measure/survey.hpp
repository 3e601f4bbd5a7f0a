#pragma once
// What a technician checks at commissioning and in the field, from a
// disparity map: the box's height and tilt above the reference surface and
// how much of the region of interest it sees (tare), and the diameter of a
// reference sphere (check).
#include <Eigen/Core>
#include <vector>

#include "sw/core/geometry/rectification.hpp"
#include "sw/core/image/plane.hpp"
#include "sw/core/measure/plane_fit.hpp"

namespace sw::core {

// Points of a disparity map in the rectified left camera frame, metres;
// pixels where `mask` is 0 (mask may be empty: all) or the disparity is
// unknown are skipped. `pixel` receives their image positions if given.
[[nodiscard]] std::vector<Eigen::Vector3d> points_of(const Rectification& rect, const Disparity& d, const Gray8* mask,
                                                     std::vector<Eigen::Vector2i>* pixel = nullptr, int step = 1);

struct TareSurvey {
  double camera_height_m = 0, tilt_deg = 0;
  double coverage = 0;  // fraction of the region of interest with a disparity
  Plane3 floor;
};
// Throws Error(kNoTexture) when no reference plane is found.
[[nodiscard]] TareSurvey survey_tare(const Rectification& rect, const Disparity& tare, const PlaneFitParams& p,
                                     double roi_fraction);

struct SphereFit {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius_m = 0, rms_m = 0;
  int points = 0;
};
// Algebraic least squares |X|^2 + D.X + F = 0 then Gauss-Newton on the
// geometric distances; needs >= 10 points spread over the cap. Throws
// Error(kInvalidArgument) otherwise.
[[nodiscard]] SphereFit fit_sphere(const std::vector<Eigen::Vector3d>& pts);

}  // namespace sw::core

#pragma once
// Robust plane fit: RANSAC on a subsample, then least squares in a
// narrowing band around the best candidate (the reference floor, the box's height and tilt above it).
#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace sw::core {

struct Plane3 {
  Eigen::Vector3d n{0, 0, -1};  // unit normal, pointing towards the camera (n.z < 0 in camera frame)
  double c = 0;                 // n . X = c for points X on the plane; c < 0: distance to the camera is -c
  [[nodiscard]] double distance_to_camera() const { return -c; }
  [[nodiscard]] double height_of(const Eigen::Vector3d& X) const { return n.dot(X) - c; }  // > 0 above (towards the camera)
};

struct PlaneFitParams {
  int iterations = 400;
  double inlier_m = 0.004;       // a point this close to a candidate counts for it
  std::uint32_t seed = 12345;    // fixed: the same data gives the same plane
  // The box looks down: the reference is a surface facing the camera, not a
  // hopper wall. Candidates tilted more than this from the optical axis are
  // not considered.
  double max_tilt_deg = 25.0;
  Eigen::Vector3d axis{0, 0, -1};   // ... from this direction (unit; default the optical axis, towards the camera)
  int neighbourhood_px = 24;        // candidates are fitted to cells of this size
  double min_inlier_fraction = 0.02;
};

// `plane` replaced by the least-squares plane of the points within `band`
// of it (the normal is their smallest principal axis, turned to the side of
// the old one; the offset through their mean). False, and `plane` kept,
// when fewer than 3 points are within the band.
bool least_squares_in_band(const std::vector<Eigen::Vector3d>& pts, double band, Plane3& plane);

// Candidate planes are the least-squares planes of the points in one cell
// of neighbourhood_px in the image (`pixel`, same order as `pts`): a small
// floor among hopper walls is found by local candidates long before three
// random points of the whole view all land on it. Every new best candidate
// is pulled onto its whole plane (least squares in a narrowing band) before
// it is scored. Returns false when there are fewer than 3 points or no
// candidate gets min_inlier_fraction of the points.
bool fit_plane(const std::vector<Eigen::Vector3d>& pts, const std::vector<Eigen::Vector2i>& pixel,
               const PlaneFitParams& p, Plane3& out, std::vector<std::uint8_t>* inlier = nullptr);

}  // namespace sw::core

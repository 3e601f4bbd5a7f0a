#pragma once
// Volume of the material between the reference (tare surface or fitted
// floor) and the load surface, from two disparity maps of the same
// rectified left view.
//
// Integration: each rectified pixel is a pyramid of solid angle
// cos^3(theta)/f^2; the material inside it lies between depths Z (load) and
// Z_ref (reference) along the same rays, a volume of (Z_ref^3 - Z^3)/(3 f^2)
// whatever the viewing angle. Summed over the material region this is the
// integral of (surface - reference) with no resampling of either surface:
// tare and load are compared pixel for pixel. The prism sum over a Delaunay
// triangulation of the points projected on the reference plane (the
// weighing paper's method) is computed beside it as an independent check.
#include <string>
#include <utility>
#include <vector>

#include "sw/core/geometry/rectification.hpp"
#include "sw/core/image/plane.hpp"
#include "sw/core/util/executor.hpp"
#include "sw/core/measure/plane_fit.hpp"

namespace sw::core {

struct MeasureParams {
  double min_valid_fraction = 0.6;   // refuse a volume when less of the region has a measured disparity
  double view_fraction = 1.0;        // the part of the frame that is measured (region of interest): the
                                     // reference view's validity is judged relative to it
  double noise_k = 5.0;              // region grows down to noise_k x the floor's height noise
  double min_threshold_m = 0.0015;   // ... but never below this
  int margin_px = 3;                 // the region is widened by this (the pile's thin edge)
  int min_region_px = 64;            // smaller blobs are noise
  int prism_stride = 4;              // prism cross-check: one point per stride x stride pixels
  double prism_max_edge = 5.0;       // drop triangles longer than this x stride x GSD (bridging)
  PlaneFitParams plane;
};

struct MeasureResult {
  double volume_m3 = 0, volume_prism_m3 = 0;
  double max_height_m = 0, mean_height_m = 0, footprint_area_m2 = 0;
  double valid_fraction = 0, filled_fraction = 0;
  double camera_height_m = 0, tilt_deg = 0;
  double threshold_low_m = 0, threshold_high_m = 0;
  long region_px = 0;
  bool region_touches_border = false;  // then part of the material may be out of view
  Plane3 floor;
  Plane<float> height;  // per pixel, metres above the reference (+inf unknown)
  Gray8 region;         // 1 inside the material region
  std::vector<std::pair<std::string, double>> times;  // stage, milliseconds
};

// `tare` may be empty: then the reference is the plane fitted to the floor
// visible in `load`. Throws Error(kNoTexture) when the reference cannot be
// found or too little of the region was measured.
// Independent stages (the two depth maps, the plane fit and the tare's hole
// filling, the integral and the prism cross-check) run side by side on `ex`;
// the result does not depend on it.
[[nodiscard]] MeasureResult measure_volume(const Rectification& rect, const Disparity& tare, const Disparity& load,
                                           const MeasureParams& p, Executor* ex = nullptr);

// Marks as unknown (+inf) the disparities the rectified views cannot stand
// behind: pixels outside the left raw frame, matches outside the right raw
// frame (masks from remap: 1 = outside), and a border band of `border` px.
void mask_unseen(Disparity& disp, const Gray8& outside_left, const Gray8& outside_right, int border);

// Fills +inf values of a map by push-pull interpolation (valid-weighted
// averages on a pyramid, pushed back down); fixed order of operations.
void fill_invalid(Plane<float>& map);

// Otsu's threshold of the finite values in [lo, hi] with `bins` bins.
[[nodiscard]] double otsu_threshold(const std::vector<float>& values, double lo, double hi, int bins = 256);

}  // namespace sw::core

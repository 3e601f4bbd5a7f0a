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
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "sw/core/geometry/rectification.hpp"
#include "sw/core/image/plane.hpp"
#include "sw/core/util/executor.hpp"
#include "sw/core/measure/plane_fit.hpp"
#include "sw/core/measure/volume_stages.hpp"

namespace sw::core {

struct MeasureParams {
  double min_valid_fraction = 0.6;   // refuse a volume when less of the region has a measured disparity
  double view_fraction = 1.0;        // the part of the frame that is measured (region of interest): the
                                     // reference view's validity is judged relative to it
  // The working range above the reference, as a fraction of the camera's
  // height over it: material standing higher than 40 % of the way to the
  // camera is outside what the box is built for (its lenses' depth of field
  // and the LEDs' spread are set for the floor), and the measurable area is
  // where matches of every depth in this range stay inside the right view.
  double work_height_fraction = 0.4;
  double work_below_fraction = 0.02; // ... and 2 % below the fitted reference (floors that sag)
  int smooth_px = 3;                 // radius of the box mean before the region test (7 x 7 pixels)
  NoiseFloorParams noise;
  RegionParams region;
  SkirtParams skirt;
  int prism_stride = 4;              // prism cross-check: one point per stride x stride pixels
  double prism_max_edge = 5.0;       // drop triangles longer than this x stride x GSD (bridging)
  // Uncertainty inputs.
  double subpixel_bias_px = 0.01;    // bound of the refinement's bias on planes (docs/disparity.md: worst 0.0097 px)
  int noise_corr_px = 7;             // disparity errors are correlated over about this square (the census
                                     // window and the aggregation's reach)
  double fill_rel_u = 0.1;           // interpolated depths: 10 % of the volume they carry, standard
  double shallowest_repose_slope = 0.46630765815499858;  // tan 25 degrees, the shallowest angle of repose:
                                                          // bound of what lies past an unmeasured edge
  double prism_rel_u = 0.0025;       // the prism sum's own discretisation (docs/volume.md: up to 0.3 %)
  double calib_f_rel_u = 0, calib_b_rel_u = 0;  // standard uncertainties of f and B (calib.yml *_std)
  // Gates.
  double max_floor_offset_px = 0.1;  // the empty floor within this of the reference
  double min_empty_fraction = 0.02;  // at least this much of the measurable area is empty floor
  double max_noise_px = 0.5;         // per-pixel noise the box stands behind
  double max_below_fraction = 0.005; // surface under the reference
  // A region touching the unmeasured area is inconsistent when what may lie
  // past the contact (unmeasured_edge, its bound) exceeds this share of the
  // volume: a few outline pixels of a skirt in a frame corner are not.
  double max_unmeasured_share = 0.001;
  // A skirt that runs into the unmeasured area is extrapolated past it
  // (skirt_past_unmeasured) up to this share of the volume, half the 1 %
  // target: more is a guess at what the box cannot see.
  double max_skirt_past_share = 0.005;
  // The unmeasured area changed since the tare (by more than
  // unmeasured_change_px) in a compact blob larger than this share of the
  // frame (unmeasured_change): the band's false matches repeat while the
  // floor there is the same.
  double max_unmeasured_change = 0.002;
  double unmeasured_change_px = 1.0;
  double expected_camera_height_m = 0;  // declared mount height, 0: none
  double camera_height_tolerance = 0.02;
  PlaneFitParams plane;
};

struct MeasureResult {
  double volume_m3 = 0, volume_prism_m3 = 0, volume_u_m3 = 0;
  double skirt_tail_m3 = 0;          // the skirt past the region's last ring, included in volume_m3
  double skirt_past_unmeasured_m3 = 0;  // the skirt past the unmeasured edge, included in volume_m3
  double max_height_m = 0, mean_height_m = 0, footprint_area_m2 = 0;
  double valid_fraction = 0, filled_fraction = 0;
  double camera_height_m = 0, tilt_deg = 0;
  const char* reference = "";        // what camera_height_m is measured to
  double threshold_low_m = 0, threshold_high_m = 0;  // the region's thresholds at the reference under the optical axis
  long region_px = 0;
  long false_match_px = 0;           // components dropped from the region as false matches
  bool region_touches_border = false;  // the region reaches the unmeasured area or the frame's edge
  double measurable_fraction = 0;    // of the frame
  double unmeasured_area_m2 = 0;     // of the reference plane in view that is not measurable
  double validity = 0;               // 1 - the region outline's share on the unmeasured area (0 with no region)
  double unmeasured_changed = 0;     // largest blob of the unmeasured area changed since the tare, share of the frame
  NoiseFloor noise;
  Skirt skirt;
  Uncertainty uncertainty;
  std::uint32_t inconsistent = 0;    // Inconsistency bits
  [[nodiscard]] bool valid() const { return inconsistent == 0; }
  Plane3 floor;
  Plane<float> height;  // per pixel, metres above the reference (+inf unknown)
  Gray8 region;         // 1 inside the material region
  Gray8 measurable;     // 1 where the box can measure
  std::vector<std::pair<std::string, double>> times;  // stage, milliseconds
};

// `tare` may be empty: then the reference is the plane fitted to the floor
// visible in `load`. Throws Error(kNoTexture) when the reference cannot be
// found or too little of the region was measured.
// Independent stages (the two depth maps, the plane fit and the tare's hole
// filling, the integral and the prism cross-check) run side by side on `ex`;
// the result does not depend on it.
// `cov` says which rectified pixels show the raw frames (empty: all).
[[nodiscard]] MeasureResult measure_volume(const Rectification& rect, const Disparity& tare, const Disparity& load,
                                           const MeasureParams& p, Executor* ex = nullptr,
                                           const ViewCoverage& cov = {});

// Marks as unknown (+inf) the disparities the rectified views cannot stand
// behind: pixels outside the left raw frame, matches outside the right raw
// frame (masks from remap: 1 = outside), a border band of `border` px, and
// the band at the left edge where even the smallest disparity searched
// (`min_disp`) puts the match outside the right view (x - min_disp < border).
void mask_unseen(Disparity& disp, const Gray8& outside_left, const Gray8& outside_right, int border, int min_disp = 0);

// Fills +inf values of a map by push-pull interpolation (valid-weighted
// averages on a pyramid, pushed back down); fixed order of operations.
void fill_invalid(Plane<float>& map);

// Otsu's threshold of the finite values in [lo, hi] with `bins` bins.
[[nodiscard]] double otsu_threshold(const std::vector<float>& values, double lo, double hi, int bins = 256);

}  // namespace sw::core

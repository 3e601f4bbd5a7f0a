#pragma once
// The measuring pipeline as the appliance and the measure command use it:
// rectification maps made once per calibration, the tare kept between
// cycles, one measurement per raw frame pair.
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "sw/core/geometry/calibration.hpp"
#include "sw/core/geometry/rectification.hpp"
#include "sw/core/measure/materials.hpp"
#include "sw/core/measure/measurable.hpp"
#include "sw/core/measure/exposure.hpp"
#include "sw/core/measure/sharpness.hpp"
#include "sw/core/measure/survey.hpp"
#include "sw/core/measure/volume.hpp"
#include "sw/core/measure/zero_change.hpp"
#include "sw/core/stereo/matcher.hpp"
#include "sw/core/util/executor.hpp"

namespace sw::app {

struct Measurement {
  core::MeasureResult volume;
  core::MassResult mass;
  core::Material material;
  core::MatchResult load_match;          // for diagnostics
  core::Gray8 rect_left, rect_right;     // rectified load pair
  core::Sharpness view;                  // against the tare's image (unknown without one)
  core::Exposure exposure;               // of the captured pair, the worse camera's
  core::StageTimes times;
};

// What a parameter set decides about measuring (defaults: the schema's).
struct MeasurerSettings {
  // Working distances of the box: they set the disparity range searched.
  double min_distance_m = 0.4, max_distance_m = 10.0;
  // The matcher's census window and border replication make the outermost
  // pixels unreliable; they are treated as unmeasured.
  int border_px = 4;
  // Region of interest, fractions of the rectified frame: x0, y0, x1, y1.
  double roi[4] = {0, 0, 1, 1};
  core::MatcherParams matcher;    // min_disp / max_disp are set from the distances
  core::MeasureParams measure;
};

class Measurer {
 public:
  Measurer(const core::StereoCalibration& calib, core::Executor& ex, const MeasurerSettings& s = {});

  // A tare not yet in force: its disparity map and its rectified left image.
  struct TareCandidate {
    core::Disparity map;
    core::Gray8 rect_left;
  };
  // Throws core::Error (sizes, texture, too little of the region matched);
  // nothing of the measurer's state changes.
  [[nodiscard]] TareCandidate propose_tare(const core::Gray8& raw_left, const core::Gray8& raw_right);
  // Commissioning: the per-pixel median of several tare pairs (noise and a
  // passing shadow average out), checked like propose_tare, and its survey.
  [[nodiscard]] TareCandidate propose_tare_median(const std::vector<std::pair<const core::Gray8*, const core::Gray8*>>& pairs,
                                                  core::TareSurvey* survey);
  void adopt_tare(TareCandidate c);
  // How far the candidate would move the zero from the tare in force (which
  // must exist): added and removed measured as a load is, both ways (the
  // candidate over the tare in force, the tare in force over the
  // candidate), and the share of the view both maps know. A pixel sum
  // between the two maps counts every mismatch: on the lab scene 7.0 litres
  // added and 3.1 removed for a pile of 2.8. Throws core::Error when a way
  // cannot be measured.
  struct ZeroChange {
    double net_m3 = 0, added_m3 = 0, removed_m3 = 0;
    double compared_fraction = 0;
  };
  [[nodiscard]] ZeroChange zero_change(const TareCandidate& c);
  // The tare in force's working volume (core::working_volume).
  [[nodiscard]] double working_volume() const;
  // propose_tare then adopt_tare.
  void set_tare(const core::Gray8& raw_left, const core::Gray8& raw_right) { adopt_tare(propose_tare(raw_left, raw_right)); }
  [[nodiscard]] bool has_tare() const { return !tare_.empty(); }
  // No tare in force any more (a set that names none, or another one).
  void clear_tare() {
    tare_ = {};
    tare_left_ = {};
  }
  [[nodiscard]] const core::Disparity& tare() const { return tare_; }
  // A stored tare (its disparity map); throws core::Error(kSizeMismatch)
  // when it does not fit this calibration's rectified frame.
  void set_tare_map(core::Disparity d);
  // The tare's left image, for the check of the unmeasured area (kept by
  // set_tare; give it beside a stored map). Without it the check uses the
  // disparity maps alone.
  void set_tare_image(const core::Gray8& raw_left);
  // The same, already rectified (as stored beside a tare); throws
  // core::Error(kSizeMismatch) when it does not fit the rectified frame.
  void set_tare_rectified_image(core::Gray8 rect_left);
  // The tare's rectified left image (empty when none is held).
  [[nodiscard]] const core::Gray8& tare_image() const { return tare_left_; }
  // Field check: a sphere fitted to the upper cap (above 55 % of the
  // maximum height) of the material region of a measurement.
  [[nodiscard]] core::SphereFit fit_reference_sphere(const Measurement& m) const;
  // Throws core::Error; nothing of the measurer's state changes then.
  [[nodiscard]] Measurement measure(const core::Gray8& raw_left, const core::Gray8& raw_right,
                                    const core::Material& material);
  [[nodiscard]] const core::MatcherParams& matcher_params() const { return mp_; }

 private:
  static core::Gray8 unchanged_view(const core::MeasureResult& v);
  core::Disparity disparity(const core::Gray8& l, const core::Gray8& r, core::Gray8* rl, core::Gray8* rr,
                            core::MatchResult* keep);
  void mask_outside_roi(core::Disparity& d) const;
  core::StereoCalibration calib_;
  MeasurerSettings set_;
  core::Rectification rect_;
  core::RemapTable map_l_, map_r_;
  core::MatcherParams mp_;
  core::MeasureParams meas_;
  core::Executor& ex_;
  core::SgmWorkspace ws_;
  core::Disparity tare_;
  core::Gray8 tare_left_;   // rectified
  core::ViewCoverage cov_;  // which rectified pixels show the raw frames (from the last remap)
};

}  // namespace sw::app

#include "appliance/measurer.hpp"

#include <chrono>
#include <algorithm>
#include <cmath>

#include "sw/core/error.hpp"
#include "sw/core/stereo/postprocess.hpp"

namespace sw::app {
namespace {
using Clock = std::chrono::steady_clock;
double ms(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }
// A view of which more than this fraction sees a single grey level over
// the census window is refused as textureless: the matcher would still
// give disparities there, carried in from the few textured pixels (a
// uniform frame got 55-68 % of its region "measured"). Scenes with texture
// are far below: 0-1.9 % of the rendered test scenes' rectified views
// (pile-2.5m-2m3 the most), and sensor noise keeps real frames lower.
constexpr double kMaxFlatFraction = 0.5;
}  // namespace

Measurer::Measurer(const core::StereoCalibration& calib, core::Executor& ex, const MeasurerSettings& s)
    : calib_(calib), set_(s), mp_(s.matcher), meas_(s.measure), ex_(ex) {
  meas_.view_fraction = (s.roi[2] - s.roi[0]) * (s.roi[3] - s.roi[1]);
  rect_ = core::rectify(calib_);
  meas_.calib_f_rel_u = calib_.f_rect_std_px / rect_.f;
  meas_.calib_b_rel_u = calib_.baseline_std_m / rect_.baseline;
  ex_.run(2, [&](int k) { (k == 0 ? map_l_ : map_r_) = core::make_remap(calib_, rect_, k); });
  const double fb = rect_.f * rect_.baseline;
  mp_.min_disp = static_cast<int>(std::floor(fb / set_.max_distance_m));
  mp_.max_disp = std::min({static_cast<int>(std::ceil(fb / set_.min_distance_m)), rect_.width / 2, 1023});
  if (mp_.max_disp <= mp_.min_disp + 16) mp_.max_disp = mp_.min_disp + 16;
}

core::Disparity Measurer::disparity(const core::Gray8& l, const core::Gray8& r, core::Gray8* rl, core::Gray8* rr,
                                    core::MatchResult* keep) {
  if (l.width() != r.width() || l.height() != r.height())
    throw core::Error(core::ErrorCode::kSizeMismatch, "left and right frames differ in size");
  auto t0 = Clock::now();
  core::Gray8 out_l, out_r, a, b;
  ex_.run(2, [&](int k) {
    if (k == 0)
      a = core::remap(l, map_l_, &out_l);
    else
      b = core::remap(r, map_r_, &out_r);
  });
  const double t_remap = ms(t0);
  {
    const int W = a.width(), H = a.height();
    const bool wide = mp_.sgm.census == core::CensusWindow::k9x7;
    const double flat = core::flat_fraction(
        a, wide ? 4 : 2, wide ? 3 : 2, static_cast<int>(std::floor(set_.roi[0] * W)),
        static_cast<int>(std::floor(set_.roi[1] * H)), static_cast<int>(std::ceil(set_.roi[2] * W)),
        static_cast<int>(std::ceil(set_.roi[3] * H)), &out_l, ex_);
    if (flat > kMaxFlatFraction)
      throw core::Error(core::ErrorCode::kNoTexture, "the view has no texture: " + std::to_string(100 * flat) +
                                                         " % of the region of interest is a single grey level over "
                                                         "the census window (dark, overexposed or covered?)");
  }
  core::MatchResult m = core::match(a, b, mp_, ex_, &ws_);
  m.times.insert(m.times.begin(), {"rectify", t_remap});
  core::mask_unseen(m.disp, out_l, out_r, set_.border_px, mp_.min_disp);
  cov_.outside_left = std::move(out_l);
  cov_.outside_right = std::move(out_r);
  cov_.border_px = set_.border_px;
  mask_outside_roi(m.disp);
  core::Disparity d = std::move(m.disp);
  if (keep) {
    m.disp = core::Disparity(d.width(), d.height());
    for (int y = 0; y < d.height(); ++y)
      for (int x = 0; x < d.width(); ++x) m.disp.at(x, y) = d.at(x, y);
    *keep = std::move(m);
  }
  if (rl) *rl = std::move(a);
  if (rr) *rr = std::move(b);
  return d;
}

void Measurer::mask_outside_roi(core::Disparity& d) const {
  const int W = d.width(), H = d.height();
  const int x0 = static_cast<int>(std::floor(set_.roi[0] * W)), y0 = static_cast<int>(std::floor(set_.roi[1] * H));
  const int x1 = static_cast<int>(std::ceil(set_.roi[2] * W)), y1 = static_cast<int>(std::ceil(set_.roi[3] * H));
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if (x < x0 || x >= x1 || y < y0 || y >= y1) d.at(x, y) = INFINITY;
}

void Measurer::set_tare_map(core::Disparity d) {
  if (d.width() != rect_.width || d.height() != rect_.height)
    throw core::Error(core::ErrorCode::kSizeMismatch, "stored tare is " + std::to_string(d.width()) + "x" +
                                                          std::to_string(d.height()) + ", the rectified frame " +
                                                          std::to_string(rect_.width) + "x" + std::to_string(rect_.height));
  tare_ = std::move(d);
}

Measurer::TareCandidate Measurer::propose_tare_median(
    const std::vector<std::pair<const core::Gray8*, const core::Gray8*>>& pairs, core::TareSurvey* survey) {
  if (pairs.empty()) throw core::Error(core::ErrorCode::kInvalidArgument, "no tare pairs");
  std::vector<core::Disparity> ds;
  TareCandidate c;
  for (const auto& [l, r] : pairs) ds.push_back(disparity(*l, *r, &c.rect_left, nullptr, nullptr));
  core::Disparity med(ds[0].width(), ds[0].height());
  std::vector<float> v;
  for (int y = 0; y < med.height(); ++y)
    for (int x = 0; x < med.width(); ++x) {
      v.clear();
      for (const auto& d : ds)
        if (std::isfinite(d.at(x, y))) v.push_back(d.at(x, y));
      // known in most of the captures, else unknown
      if (2 * v.size() <= ds.size()) {
        med.at(x, y) = INFINITY;
        continue;
      }
      std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
      med.at(x, y) = v[v.size() / 2];
    }
  const core::TareSurvey s = core::survey_tare(rect_, med, meas_.plane, meas_.view_fraction);
  if (s.coverage < meas_.min_valid_fraction)
    throw core::Error(core::ErrorCode::kNoTexture, "tare refused: only " + std::to_string(100 * s.coverage) +
                                                       " % of the region of interest has a disparity");
  if (survey) *survey = s;
  c.map = std::move(med);
  return c;
}

void Measurer::adopt_tare(TareCandidate c) {
  tare_ = std::move(c.map);
  tare_left_ = std::move(c.rect_left);
}

Measurer::ZeroChange Measurer::zero_change(const TareCandidate& c) {
  ZeroChange z;
  z.compared_fraction = core::compared_fraction(tare_, c.map);
  z.added_m3 = core::measure_volume(rect_, tare_, c.map, meas_, &ex_, cov_).volume_m3;
  z.removed_m3 = core::measure_volume(rect_, c.map, tare_, meas_, &ex_, cov_).volume_m3;
  z.net_m3 = z.added_m3 - z.removed_m3;
  return z;
}

double Measurer::working_volume() const { return core::working_volume(rect_, tare_, meas_.work_height_fraction); }

core::SphereFit Measurer::fit_reference_sphere(const Measurement& m) const {
  const core::MeasureResult& v = m.volume;
  core::Gray8 cap(v.region.width(), v.region.height());
  for (int y = 0; y < cap.height(); ++y)
    for (int x = 0; x < cap.width(); ++x)
      cap.at(x, y) = v.region.at(x, y) && std::isfinite(v.height.at(x, y)) && v.height.at(x, y) > 0.55 * v.max_height_m;
  return core::fit_sphere(core::points_of(rect_, m.load_match.disp, &cap));
}

void Measurer::set_tare_image(const core::Gray8& raw_left) {
  if (raw_left.width() != rect_.width || raw_left.height() != rect_.height)
    throw core::Error(core::ErrorCode::kSizeMismatch, "tare image does not fit the calibration");
  tare_left_ = core::remap(raw_left, map_l_, nullptr);
}

void Measurer::set_tare_rectified_image(core::Gray8 rect_left) {
  if (rect_left.width() != tare_.width() || rect_left.height() != tare_.height())
    throw core::Error(core::ErrorCode::kSizeMismatch, "the stored tare image does not fit the tare");
  tare_left_ = std::move(rect_left);
}

Measurer::TareCandidate Measurer::propose_tare(const core::Gray8& l, const core::Gray8& r) {
  TareCandidate c;
  c.map = disparity(l, r, &c.rect_left, nullptr, nullptr);
  const core::Disparity& d = c.map;
  // A tare the measurement could not use is refused before it replaces the
  // old one; counted over the region of interest, the part that is measured.
  const double roi_px = (set_.roi[2] - set_.roi[0]) * (set_.roi[3] - set_.roi[1]) * d.width() * d.height();
  long valid = 0;
  for (int y = 0; y < d.height(); ++y)
    for (int x = 0; x < d.width(); ++x) valid += std::isfinite(d.at(x, y)) ? 1 : 0;
  if (static_cast<double>(valid) < meas_.min_valid_fraction * roi_px)
    throw core::Error(core::ErrorCode::kNoTexture, "tare refused: only " +
                                                       std::to_string(100.0 * static_cast<double>(valid) / roi_px) +
                                                       " % of the region of interest has a disparity");
  return c;
}

// Where the load left the view as the tare saw it: measurable, no material.
core::Gray8 Measurer::unchanged_view(const core::MeasureResult& v) {
  core::Gray8 use(v.measurable.width(), v.measurable.height());
  for (int y = 0; y < use.height(); ++y)
    for (int x = 0; x < use.width(); ++x) use.at(x, y) = v.measurable.at(x, y) && !v.region.at(x, y);
  return use;
}

Measurement Measurer::measure(const core::Gray8& l, const core::Gray8& r, const core::Material& material) {
  Measurement m;
  auto t0 = Clock::now();
  m.exposure = core::worse(core::exposure(l), core::exposure(r));
  const core::Disparity d = disparity(l, r, &m.rect_left, &m.rect_right, &m.load_match);
  m.times.emplace_back("disparity", ms(t0));
  t0 = Clock::now();
  m.volume = core::measure_volume(rect_, tare_, d, meas_, &ex_, cov_);
  if (!tare_left_.empty()) {  // the unmeasured area, seen by the left camera: changed since the tare?
    const double c = core::unmeasured_image_change(tare_left_, m.rect_left, m.volume.measurable, cov_.outside_left);
    m.volume.unmeasured_changed = std::max(m.volume.unmeasured_changed, c);
    if (c > meas_.max_unmeasured_change) m.volume.inconsistent |= core::kUnmeasuredChanged;
    m.view = core::sharpness(tare_left_, m.rect_left, unchanged_view(m.volume));
  }
  m.times.emplace_back("measure", ms(t0));
  m.material = material;
  m.mass = core::mass_of(m.volume.volume_m3, material, nullptr);
  return m;
}

}  // namespace sw::app

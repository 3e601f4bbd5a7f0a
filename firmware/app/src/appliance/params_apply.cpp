#include "appliance/params_apply.hpp"

#include "sw/service/error.hpp"

namespace sw::app {
namespace {
using service::ParamSet;

Eigen::Matrix3d mat3(const std::vector<double>& v) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 9; ++i) m(i / 3, i % 3) = v[static_cast<std::size_t>(i)];
  return m;
}
nlohmann::json flat(const Eigen::Matrix3d& m) {
  nlohmann::json a = nlohmann::json::array();
  for (int i = 0; i < 9; ++i) a.push_back(m(i / 3, i % 3));
  return a;
}
nlohmann::json flat5(const Eigen::Matrix<double, 5, 1>& d) {
  nlohmann::json a = nlohmann::json::array();
  for (int i = 0; i < 5; ++i) a.push_back(d(i));
  return a;
}
constexpr const char* kMaterialNames[] = {"coarse", "medium", "fine"};
constexpr const char* kDensityKeys[] = {"materials.coarse_kg_m3", "materials.medium_kg_m3", "materials.fine_kg_m3"};

}  // namespace

core::StereoCalibration calibration_of(const ParamSet& p) {
  core::StereoCalibration c;
  c.width = p.i("calibration.image_width");
  c.height = p.i("calibration.image_height");
  c.left.K = mat3(p.v("calibration.K1"));
  c.right.K = mat3(p.v("calibration.K2"));
  const auto d1 = p.v("calibration.D1"), d2 = p.v("calibration.D2"), t = p.v("calibration.T");
  for (int i = 0; i < 5; ++i) {
    c.left.D(i) = d1[static_cast<std::size_t>(i)];
    c.right.D(i) = d2[static_cast<std::size_t>(i)];
  }
  c.R = mat3(p.v("calibration.R"));
  c.T = Eigen::Vector3d(t[0], t[1], t[2]);
  return c;
}

ParamSet with_calibration(ParamSet p, const core::StereoCalibration& c) {
  p = p.with("calibration.image_width", c.width).with("calibration.image_height", c.height);
  p = p.with("calibration.K1", flat(c.left.K)).with("calibration.K2", flat(c.right.K));
  p = p.with("calibration.D1", flat5(c.left.D)).with("calibration.D2", flat5(c.right.D));
  p = p.with("calibration.R", flat(c.R)).with("calibration.T", nlohmann::json::array({c.T(0), c.T(1), c.T(2)}));
  return p;
}

MeasurerSettings measurer_settings_of(const ParamSet& p) {
  MeasurerSettings s;
  s.min_distance_m = p.f64("mount.min_distance_m");
  s.max_distance_m = p.f64("mount.max_distance_m");
  s.border_px = p.i("mount.border_px");
  const auto roi = p.v("mount.roi");
  for (int i = 0; i < 4; ++i) s.roi[i] = roi[static_cast<std::size_t>(i)];
  s.matcher.sgm.p1 = p.i("matcher.p1");
  s.matcher.sgm.p2 = p.i("matcher.p2");
  s.matcher.sgm.uniqueness = p.i("matcher.uniqueness_pct");
  s.matcher.sgm.paths = std::stoi(p.s("matcher.paths"));
  s.matcher.fill_max_area = p.i("matcher.fill_max_area");
  s.matcher.refine = p.b("matcher.refine");
  s.measure.min_valid_fraction = p.f64("measure.min_valid_fraction");
  s.measure.work_height_fraction = p.f64("measure.work_height_fraction");
  s.measure.expected_camera_height_m = p.f64("measure.mount_height_m");
  return s;
}

CaptureParams capture_of(const ParamSet& p) {
  CaptureParams c;
  c.settle_ns = static_cast<std::int64_t>(p.f64("capture.settle_ms") * 1e6);
  c.pulse_ns = static_cast<std::int64_t>(p.f64("capture.pulse_us") * 1e3);
  c.timeout_ns = static_cast<std::int64_t>(p.f64("capture.timeout_ms") * 1e6);
  c.skew_limit_ns = static_cast<std::int64_t>(p.f64("capture.skew_limit_us") * 1e3);
  c.retries = p.i("capture.retries");
  c.led_max_duty = p.f64("capture.led_max_duty");
  return c;
}

const char* density_key(int index) { return kDensityKeys[index]; }

core::Material material_of(const ParamSet& p, int index) {
  core::Material m = core::find_material(kMaterialNames[index]);
  const double d = p.f64(kDensityKeys[index]);
  if (d != m.density_kg_m3) m.source = "parameter set " + p.id;
  m.density_kg_m3 = d;
  return m;
}

void check_consistent(const ParamSet& p) {
  auto bad = [](const std::string& why) { throw service::ServiceError(service::Err::k_out_of_range, why); };
  const auto roi = p.v("mount.roi");
  if (!(roi[0] < roi[2] && roi[1] < roi[3])) bad("mount.roi: x0 < x1 and y0 < y1 are needed");
  if (!(p.f64("mount.min_distance_m") < p.f64("mount.max_distance_m")))
    bad("mount.min_distance_m must be below mount.max_distance_m");
  if (p.i("matcher.p2") < p.i("matcher.p1")) bad("matcher.p2 must be at least matcher.p1");
}

bool changes_measuring(const ParamSet& a, const ParamSet& b) {
  for (const auto& k : a.diff(b))
    for (const char* prefix : {"calibration.", "mount.", "matcher.", "measure."})
      if (k.rfind(prefix, 0) == 0 && k != "calibration.rms_px") return true;
  return false;
}

}  // namespace sw::app

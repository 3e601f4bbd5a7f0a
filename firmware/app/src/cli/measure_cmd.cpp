#include "cli/measure_cmd.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include "sw/core/geometry/calibration.hpp"
#include "sw/core/geometry/rectification.hpp"
#include "sw/core/error.hpp"
#include "sw/core/image/pfm.hpp"
#include "sw/core/image/png_io.hpp"
#include "sw/core/measure/materials.hpp"
#include "sw/core/measure/volume.hpp"
#include "sw/core/stereo/matcher.hpp"
#include "appliance/measurer.hpp"
#include "appliance/params_apply.hpp"
#include "appliance/stored_tare.hpp"
#include "cli/png_out.hpp"
#include "appliance/thread_pool.hpp"
#include "cli/report_errors.hpp"

namespace sw::app {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;



struct Options {
  std::string scene, material, save_debug;
  double density = -1;
  double expect_height = 0;
  bool json = false;
  bool fresh_tare = false;
  int threads = 2;
};

// Pictures a person would rather look at than read (--save-debug).
void write_debug(const fs::path& dir, const core::Gray8& l, const core::Gray8& r, const core::Disparity& d,
                 const core::MatcherParams& mp, const core::MeasureResult& m) {
  const int W = l.width(), H = l.height();
  // rectified pair side by side with epipolar lines every 32 rows
  cv::Mat pair(H, 2 * W, CV_8UC3);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      pair.at<cv::Vec3b>(y, x) = cv::Vec3b(l.at(x, y), l.at(x, y), l.at(x, y));
      pair.at<cv::Vec3b>(y, W + x) = cv::Vec3b(r.at(x, y), r.at(x, y), r.at(x, y));
    }
  for (int y = 16; y < H; y += 32) cv::line(pair, {0, y}, {2 * W - 1, y}, cv::Scalar(0, 255, 0), 1);
  write_bgr_png((dir / "rectified_pair.png").string(), pair);
  write_bgr_png((dir / "disparity.png").string(), coloured(d, mp.min_disp, mp.max_disp, cv::COLORMAP_TURBO));
  // height above the reference, 0 .. max, with the region outlined
  cv::Mat colour = coloured(m.height, 0.0, std::max(1e-3, m.max_height_m), cv::COLORMAP_VIRIDIS);
  cv::Mat reg(H, W, CV_8U);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) reg.at<std::uint8_t>(y, x) = m.region.at(x, y) ? 255 : 0;
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(reg, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  cv::drawContours(colour, contours, -1, cv::Scalar(0, 0, 255), 2);
  write_bgr_png((dir / "height.png").string(), colour);
  // where the box can measure (grey), the region (white), its outline on the unmeasured area (red)
  cv::Mat meas(H, W, CV_8UC3);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const std::uint8_t v = m.region.at(x, y) ? 255 : m.measurable.at(x, y) ? 110 : 0;
      meas.at<cv::Vec3b>(y, x) = cv::Vec3b(v, v, v);
    }
  write_bgr_png((dir / "measurable.png").string(), meas);
  core::write_pfm((dir / "disparity_load.pfm").string(), d);
}

double ms(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

core::Gray8 load_image(const fs::path& p) {
  if (!fs::exists(p)) throw core::Error(core::ErrorCode::kIo, "missing " + p.string());
  return core::read_png_gray(p.string());
}

// The scene's images and its stored tare map.
struct SceneImages {
  std::string key;
  std::optional<core::Disparity> stored;
  core::Gray8 ll, lr, tl, tr;  // load left, right; tare left, right (right only without a stored map)
};

// The tare: its stored map when what made it is unchanged, else matched
// from the pair (and stored). Its key and map, the load pair and the
// tare's left image (the band check's) are read side by side: each is
// serial (PNG decoding, SHA-256), the pool's workers share them. A
// failure is the lowest-numbered task's, as a serial read would report.
SceneImages read_scene(const fs::path& scene, const Options& o, const core::StereoCalibration& calib, ThreadPool& pool) {
  SceneImages in;
  const fs::path load_dir = scene / "load", tare_dir = scene / "tare";
  pool.run(4, [&](int k) {
    switch (k) {
      case 0:
        in.key = stored_tare_key(scene);
        if (!o.fresh_tare) in.stored = load_stored_tare(scene, in.key, calib.width, calib.height);
        break;
      case 1: in.ll = load_image(load_dir / "left.png"); break;
      case 2: in.lr = load_image(load_dir / "right.png"); break;
      default: in.tl = load_image(tare_dir / "left.png"); break;
    }
  });
  if (in.lr.width() != in.ll.width() || in.lr.height() != in.ll.height())
    throw core::Error(core::ErrorCode::kSizeMismatch, "the load images of the scene differ in size");
  if (!in.stored) {
    in.tr = load_image(tare_dir / "right.png");
    for (const core::Gray8* g : {&in.tr, &in.ll, &in.lr})
      if (g->width() != in.tl.width() || g->height() != in.tl.height())
        throw core::Error(core::ErrorCode::kSizeMismatch, "the four images of the scene differ in size");
  }
  return in;
}

// The result as the JSON of docs/volume.md (its key order is the output's).
nlohmann::ordered_json result_json(const Measurement& meas, const core::Material& material, const core::MatcherParams& mp,
                                   const char* tare_source) {
  const core::MeasureResult& m = meas.volume;
  const core::MassResult& mass = meas.mass;
  nlohmann::ordered_json j;
  j["volume_m3"] = m.volume_m3;
  j["volume_prism_m3"] = m.volume_prism_m3;
  j["volume_u_m3"] = m.volume_u_m3;
  j["mass_kg"] = mass.mass_kg;
  j["mass_u_kg"] = m.volume_u_m3 * material.density_kg_m3;
  j["valid"] = m.valid();
  j["inconsistent"] = core::reason_names(m.inconsistent);
  j["validity"] = m.validity;
  j["material"] = material.name;
  j["density_kg_m3"] = material.density_kg_m3;
  j["max_height_m"] = m.max_height_m;
  j["mean_height_m"] = m.mean_height_m;
  j["footprint_area_m2"] = m.footprint_area_m2;
  j["valid_fraction"] = m.valid_fraction;
  j["filled_fraction"] = m.filled_fraction;
  j["camera_height_m"] = m.camera_height_m;
  j["tilt_deg"] = m.tilt_deg;
  j["camera_height_reference"] = m.reference;
  j["measurable_fraction"] = m.measurable_fraction;
  j["unmeasured_area_m2"] = m.unmeasured_area_m2;
  j["unmeasured_changed"] = m.unmeasured_changed;
  j["view"] = {{"sharpness", meas.view.known ? nlohmann::ordered_json(meas.view.ratio) : nlohmann::ordered_json()},
               {"sharpness_pixels", meas.view.pixels}, {"window_dirty", meas.view.dirty},
               {"saturated_fraction", meas.exposure.saturated}, {"dark_fraction", meas.exposure.dark}};
  j["noise_floor"] = {{"offset_px", m.noise.offset_px}, {"sigma_px", m.noise.sigma_px},
                      {"sigma_raw_px", m.noise.sigma_raw_px}, {"empty_fraction", m.noise.empty_fraction},
                      {"below_fraction", m.noise.below_fraction}};
  j["skirt"] = {{"rings", m.skirt.rings}, {"last_mean_px", m.skirt.last_mean_px}, {"blocks", m.skirt.blocks}, {"decay_ratio", m.skirt.decay_ratio},
                {"tail_m3", m.skirt_tail_m3}, {"past_unmeasured_m3", m.skirt_past_unmeasured_m3}};
  {
    nlohmann::ordered_json u;
    for (const auto& [k, v] : m.uncertainty.components) u[k] = v;
    j["uncertainty_m3"] = u;  // standard uncertainties by component; volume_u_m3 is 2 x their root sum of squares
  }
  j["region_px"] = m.region_px;
  j["false_match_px"] = m.false_match_px;
  j["region_touches_border"] = m.region_touches_border;
  j["threshold_m"] = {m.threshold_low_m, m.threshold_high_m};
  j["disparity_range"] = {mp.min_disp, mp.max_disp};
  j["tare"] = tare_source;
  return j;
}

int run(const Options& o) {
  const auto t_all = Clock::now();
  nlohmann::ordered_json timing;
  const fs::path scene(o.scene);
  if (!fs::is_directory(scene)) throw core::Error(core::ErrorCode::kIo, "scene folder not found: " + o.scene);

  const core::Material material = o.density > 0 ? core::Material{"custom", o.density, "given on the command line", {}}
                                                : material_of(service::ParamSet::defaults(), material_index(o.material.empty() ? "medium" : o.material));

  auto t0 = Clock::now();
  const core::StereoCalibration calib = core::read_calibration((scene / "calib.yml").string());
  ThreadPool pool(o.threads);
  MeasurerSettings settings;
  settings.measure.expected_camera_height_m = o.expect_height;
  Measurer measurer(calib, pool, settings);
  timing["rectify_maps"] = ms(t0);

  t0 = Clock::now();
  SceneImages in = read_scene(scene, o, calib, pool);
  auto& [key, stored, ll, lr, tl, tr] = in;
  timing["load"] = ms(t0);

  t0 = Clock::now();
  const char* tare_source = "reused";
  if (stored) {
    measurer.set_tare_map(std::move(*stored));
    measurer.set_tare_image(tl);
  } else {
    measurer.set_tare(tl, tr);
    tare_source = store_tare(scene, key, measurer.tare()) ? "matched, stored" : "matched";
  }
  timing["tare"] = ms(t0);
  t0 = Clock::now();
  const Measurement meas = measurer.measure(ll, lr, material);
  for (const auto& [k, v] : meas.times) timing[k] = v;
  for (const auto& [k, v] : meas.load_match.times) timing["disparity." + k] = v;
  for (const auto& [k, v] : meas.volume.times) timing["measure." + k] = v;
  const core::MeasureResult& m = meas.volume;
  const core::MatcherParams& mp = measurer.matcher_params();

  if (!o.save_debug.empty()) {
    t0 = Clock::now();
    fs::create_directories(o.save_debug);
    write_debug(fs::path(o.save_debug), meas.rect_left, meas.rect_right, meas.load_match.disp, mp, m);
    core::write_pfm((fs::path(o.save_debug) / "height.pfm").string(), m.height);
    timing["save_debug"] = ms(t0);
  }
  timing["total"] = ms(t_all);

  nlohmann::ordered_json j = result_json(meas, material, mp, tare_source);
  j["timing_ms"] = timing;
  if (o.json) {
    std::cout << j.dump(1) << "\n";
  } else {
    for (auto it = j.begin(); it != j.end(); ++it) std::cout << it.key() << " " << it.value().dump() << "\n";
  }
  return 0;
}

}  // namespace

void add_measure_command(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<Options>();
  CLI::App* c = app.add_subcommand("measure", "volume and mass of the material in a scene folder (calib.yml, tare/, load/)");
  c->add_option("SCENE", o->scene, "scene folder")->required();
  auto* d = c->add_option("--density", o->density, "bulk density, kg/m^3")->check(CLI::Range(1.0, 30000.0));
  c->add_option("--material", o->material, "material from the table (coarse, medium, fine)")->excludes(d);
  c->add_flag("--json", o->json, "one JSON object");
  c->add_option("--save-debug", o->save_debug, "write rectified images and disparity maps to DIR");
  c->add_option("--threads", o->threads, "worker threads")->check(CLI::Range(1, 64));
  c->add_option("--expect-camera-height", o->expect_height,
                "declared mount height above the reference, m: a fit that disagrees by more than 2 % is flagged")
      ->check(CLI::Range(0.1, 20.0));
  c->add_flag("--fresh-tare", o->fresh_tare, "match the tare pair even if its stored map is current");
  c->callback([o, &exit_code] { exit_code = report_errors("measure", [&] { return run(*o); }); });
}

}  // namespace sw::app

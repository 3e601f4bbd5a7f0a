#include "cli/disparity_cmd.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include "sw/core/error.hpp"
#include "sw/core/image/pfm.hpp"
#include "sw/core/image/png_io.hpp"
#include "sw/core/stereo/matcher.hpp"
#include "cli/png_out.hpp"
#include "appliance/thread_pool.hpp"
#include "cli/report_errors.hpp"

namespace sw::app {
namespace {

struct Options {
  std::string left, right, out, png;
  int min_disp = 0, max_disp = -1;
  std::string census = "5x5", levels = "auto";
  int paths = 8, p1 = -1, p2 = -1, threads = 1;
  bool no_refine = false;
  bool recover = false;
  int uniqueness = -1, lr_tolerance = -1, speckle_size = -1, fill_max_area = -1, p2_gradient = -1;
  bool no_adaptive_p2 = false;
  bool wide_paths = false;
  std::string fit = "v";
  int repeat = 1;
};

// The matcher's parameters: its defaults, then what the options change.
core::MatcherParams matcher_params(const Options& o) {
  core::MatcherParams p;
  p.min_disp = o.min_disp;
  p.max_disp = o.max_disp;
  p.sgm.census = o.census == "9x7" ? core::CensusWindow::k9x7 : core::CensusWindow::k5x5;
  if (p.sgm.census == core::CensusWindow::k9x7) {  // costs reach 62 instead of 24
    p.sgm.p1 = 18;
    p.sgm.p2 = 220;
  }
  p.sgm.paths = o.paths;
  if (o.p1 > 0) p.sgm.p1 = o.p1;
  if (o.p2 > 0) p.sgm.p2 = o.p2;
  p.levels = o.levels == "auto" ? 0 : std::stoi(o.levels);
  p.refine = !o.no_refine;
  p.recover.enabled = o.recover;
  if (o.uniqueness >= 0) p.sgm.uniqueness = o.uniqueness;
  if (o.lr_tolerance >= 0) p.sgm.lr_tolerance = o.lr_tolerance;
  if (o.speckle_size >= 0) p.speckle_size = o.speckle_size;
  if (o.fill_max_area >= 0) p.fill_max_area = o.fill_max_area;
  if (o.p2_gradient > 0) p.sgm.p2_gradient = o.p2_gradient;
  if (o.no_adaptive_p2) p.sgm.adaptive_p2 = false;
  if (o.wide_paths) p.sgm.byte_paths = false;
  p.sgm.fit = o.fit == "parabola" ? core::SubpixelFit::kParabola
              : o.fit == "none"   ? core::SubpixelFit::kNone
                                  : core::SubpixelFit::kSymmetricV;
  return p;
}

int run(const Options& o) {
  using Clock = std::chrono::steady_clock;
  const auto t_all = Clock::now();
  const core::MatcherParams p = matcher_params(o);

  auto t0 = Clock::now();
  const core::Gray8 left = core::read_png_gray(o.left);
  const core::Gray8 right = core::read_png_gray(o.right);
  const double t_load = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();

  ThreadPool pool(o.threads);
  // --repeat: match the same pair again in this process, as the appliance
  // does every cycle; each run's time is printed, the last result is kept.
  // The previous result is let go before the next match, as the appliance
  // lets a cycle's map go before the next cycle's match (kept alive, its
  // 6 MB made the next match's planes come from fresh pages).
  core::MatchResult r;
  core::SgmWorkspace workspace;
  std::vector<double> t_runs;
  std::vector<core::StageTimes> stage_runs;
  for (int k = 0; k < o.repeat; ++k) {
    r = core::MatchResult{};
    t0 = Clock::now();
    r = core::match(left, right, p, pool, &workspace);
    t_runs.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    stage_runs.push_back(r.times);
    if (o.repeat > 1) std::printf("timing_ms run %.2f\n", t_runs.back());
  }
  // Stage times and the match time: medians over the runs (a stage that
  // occurs twice in a run, like a refinement iteration, is kept apart).
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  for (std::size_t i = 0; i < r.times.size(); ++i) {
    std::vector<double> v;
    for (const auto& st : stage_runs) v.push_back(st[i].second);
    r.times[i].second = median(v);
  }
  const double t_match = median(t_runs);

  t0 = Clock::now();
  core::write_pfm(o.out, r.disp);
  if (!o.png.empty()) write_bgr_png(o.png, coloured(r.disp, p.min_disp, p.max_disp, cv::COLORMAP_TURBO));
  const double t_save = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();

  long valid = 0;
  for (int y = 0; y < r.disp.height(); ++y)
    for (int x = 0; x < r.disp.width(); ++x) valid += std::isfinite(r.disp.at(x, y)) ? 1 : 0;
  std::printf("size %dx%d  range [%d, %d]  levels %zu  threads %d\n", left.width(), left.height(), p.min_disp,
              p.max_disp, r.levels.size(), o.threads);
  for (const auto& l : r.levels)
    std::printf("level %dx%d  range [%d, %d]  mean window %.1f  volume %.1f MB\n", l.width, l.height, l.min_disp,
                l.max_disp, l.mean_window, static_cast<double>(l.volume_entries) * 2.0 / 1e6);
  std::printf("timing_ms load %.1f\n", t_load);
  for (const auto& [name, ms] : r.times) std::printf("timing_ms %s %.2f\n", name.c_str(), ms);
  std::printf("timing_ms match %.2f\n", t_match);
  std::printf("timing_ms save %.1f\n", t_save);
  std::printf("timing_ms total %.1f\n", std::chrono::duration<double, std::milli>(Clock::now() - t_all).count());
  std::printf("density %.4f\n", static_cast<double>(valid) / (static_cast<double>(r.disp.width()) * r.disp.height()));
  return 0;
}

}  // namespace

void add_disparity_command(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<Options>();
  CLI::App* c = app.add_subcommand("disparity", "disparity map of a rectified pair (PFM, +inf = invalid)");
  c->add_option("LEFT", o->left, "left rectified image (PNG)")->required();
  c->add_option("RIGHT", o->right, "right rectified image (PNG)")->required();
  c->add_option("OUT", o->out, "output PFM")->required();
  c->add_option("--max-disp", o->max_disp, "largest disparity searched (inclusive)")->required()->check(CLI::Range(1, 4095));
  c->add_option("--min-disp", o->min_disp, "smallest disparity searched")->check(CLI::Range(0, 4094));
  c->add_option("--census", o->census, "census window")->check(CLI::IsMember({"5x5", "9x7"}));
  c->add_option("--paths", o->paths, "aggregation paths")->check(CLI::IsMember({4, 8}));
  c->add_option("--p1", o->p1, "penalty of a one-disparity step");
  c->add_option("--p2", o->p2, "penalty of a larger jump");
  c->add_option("--levels", o->levels, "pyramid levels: auto or K >= 1");
  c->add_option("--threads", o->threads, "worker threads")->check(CLI::Range(1, 64));
  c->add_option("--png", o->png, "also write the disparity in colour");
  c->add_flag("--no-refine", o->no_refine, "skip the photometric sub-pixel refinement");
  c->add_flag("--recover", o->recover, "recover thin structures the pyramid lost (full resolution; see docs/disparity.md)");
  c->add_option("--uniqueness", o->uniqueness, "percent the second best must exceed the best by")->check(CLI::Range(0, 99));
  c->add_option("--lr-tolerance", o->lr_tolerance, "left-right check tolerance, px")->check(CLI::Range(0, 64));
  c->add_option("--speckle-size", o->speckle_size, "largest speckle removed, px")->check(CLI::Range(0, 1 << 20));
  c->add_option("--fill-max-area", o->fill_max_area, "largest enclosed hole filled, px")->check(CLI::Range(0, 1 << 24));
  c->add_option("--p2-gradient", o->p2_gradient, "intensity step that halves P2")->check(CLI::Range(1, 255));
  c->add_flag("--no-adaptive-p2", o->no_adaptive_p2, "constant P2");
  c->add_flag("--wide-paths", o->wide_paths, "keep path values in 16 bits everywhere (same result, slower; for comparison)");
  c->add_option("--repeat", o->repeat, "match the pair N times in this process (timing)")->check(CLI::Range(1, 1000));
  c->add_option("--fit", o->fit, "sub-pixel fit on the aggregated costs (before refinement)")
      ->check(CLI::IsMember({"v", "parabola", "none"}));
  c->callback([o, &exit_code] { exit_code = report_errors("disparity", [&] { return run(*o); }); });
}

}  // namespace sw::app

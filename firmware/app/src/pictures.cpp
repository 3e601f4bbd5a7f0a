#include "pictures.hpp"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sw/core/image/png_io.hpp"

namespace sw::app {
namespace {

// Finite values scaled to 1..255 over their own range; unknown is 0.
core::Gray8 scaled(const core::Plane<float>& f) {
  float lo = INFINITY, hi = -INFINITY;
  for (int y = 0; y < f.height(); ++y)
    for (int x = 0; x < f.width(); ++x)
      if (std::isfinite(f.at(x, y))) {
        lo = std::min(lo, f.at(x, y));
        hi = std::max(hi, f.at(x, y));
      }
  core::Gray8 g(f.width(), f.height());
  const float span = hi > lo ? hi - lo : 1.0f;
  for (int y = 0; y < f.height(); ++y)
    for (int x = 0; x < f.width(); ++x) {
      const float v = f.at(x, y);
      g.at(x, y) = std::isfinite(v) ? static_cast<std::uint8_t>(1 + std::lround(254.0f * (v - lo) / span)) : 0;
    }
  return g;
}

}  // namespace

std::string encode_picture(const Pictures& p, int kind, const std::string& tmp_dir) {
  core::Gray8 made;
  const core::Gray8* g = &made;
  switch (kind) {
    case 0: g = &p.raw_left; break;
    case 1: g = &p.raw_right; break;
    case 2: g = &p.m.rect_left; break;
    case 3: g = &p.m.rect_right; break;
    case 4: made = scaled(p.m.load_match.disp); break;
    case 5: made = scaled(p.m.volume.height); break;
    default: return {};
  }
  const auto path = std::filesystem::path(tmp_dir) / ("picture-" + std::to_string(::getpid()) + ".png");
  core::write_png_gray(path.string(), *g);
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  std::filesystem::remove(path);
  return s.str();
}

}  // namespace sw::app

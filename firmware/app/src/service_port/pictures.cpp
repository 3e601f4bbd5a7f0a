#include "service_port/pictures.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "sw/core/image/png_io.hpp"

namespace sw::app {
namespace {

// Finite values scaled to 1..255 between their 0.5th and 99.5th
// percentiles (a few wild values would otherwise flatten the picture);
// unknown is 0. `floor_at_zero`: heights start at the reference surface.
core::Gray8 scaled(const core::Plane<float>& f, bool floor_at_zero) {
  std::vector<float> v;
  for (int y = 0; y < f.height(); ++y)
    for (int x = 0; x < f.width(); ++x)
      if (std::isfinite(f.at(x, y))) v.push_back(f.at(x, y));
  float lo = 0, hi = 1;
  if (!v.empty()) {
    auto at = [&](double q) {
      auto it = v.begin() + static_cast<long>(q * static_cast<double>(v.size() - 1));
      std::nth_element(v.begin(), it, v.end());
      return *it;
    };
    lo = at(0.005);
    hi = at(0.995);
  }
  if (floor_at_zero) lo = std::max(lo, 0.0f);
  core::Gray8 g(f.width(), f.height());
  const float span = hi > lo ? hi - lo : 1.0f;
  for (int y = 0; y < f.height(); ++y)
    for (int x = 0; x < f.width(); ++x) {
      const float t = std::clamp((f.at(x, y) - lo) / span, 0.0f, 1.0f);
      g.at(x, y) = std::isfinite(f.at(x, y)) ? static_cast<std::uint8_t>(1 + std::lround(254.0f * t)) : 0;
    }
  return g;
}

}  // namespace

std::string encode_picture(const Pictures& p, service::decl::ImageKind kind) {
  using K = service::decl::ImageKind;
  switch (kind) {
    case K::k_raw_left: return core::encode_png_gray(p.raw_left);
    case K::k_raw_right: return core::encode_png_gray(p.raw_right);
    case K::k_rect_left: return core::encode_png_gray(p.m.rect_left);
    case K::k_rect_right: return core::encode_png_gray(p.m.rect_right);
    case K::k_disparity: return core::encode_png_gray(scaled(p.m.load_match.disp, false));
    case K::k_height: return core::encode_png_gray(scaled(p.m.volume.height, true));
    case K::k_capture_left:
    case K::k_capture_right: break;
  }
  return {};
}

}  // namespace sw::app

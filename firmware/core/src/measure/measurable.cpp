#include "sw/core/measure/measurable.hpp"

#include <Eigen/Core>
#include <cmath>

namespace sw::core {
namespace {

// Whether rectified right column u (real) of row y shows the right raw
// frame: both pixels of the bilinear pair inside the trusted border.
bool right_sees(const ViewCoverage& cov, int width, int y, double u) {
  const double fl = std::floor(u);
  if (fl < cov.border_px || fl + 1 >= width - cov.border_px) return false;
  if (cov.empty()) return true;
  const int xr = static_cast<int>(fl);
  return cov.outside_right.at(xr, y) == 0 && cov.outside_right.at(xr + 1, y) == 0;
}

}  // namespace

Gray8 measurable_area(const Rectification& rect, const ViewCoverage& cov, const Plane3& reference,
                      const WorkingRange& range, int width, int height) {
  Gray8 m(width, height);
  const double fb = rect.f * rect.baseline;
  const int b = cov.border_px;
  const double c_near = reference.c + range.above_m, c_far = reference.c - range.below_m;
  for (int y = b; y < height - b; ++y) {
    // n . ray is linear along the row: (n.x (x - cx) + n.y (y - cy)) / f + n.z
    const double row = reference.n.y() * (y - rect.cy) / rect.f + reference.n.z();
    const double step = reference.n.x() / rect.f;
    for (int x = b; x < width - b; ++x) {
      if (!cov.empty() && cov.outside_left.at(x, y)) continue;
      // the depth along this ray of the plane at height h: c_h / (n . ray)
      const double nr = row + step * (x - rect.cx);
      const double z_near = c_near / nr, z_far = c_far / nr;
      m.at(x, y) = z_near > 0 && z_far > 0 && right_sees(cov, width, y, x - fb / z_near) &&
                   right_sees(cov, width, y, x - fb / z_far);
    }
  }
  // erode (square window of 2 k + 1, as a row then a column minimum), so no
  // pixel next to the unmeasured area counts; the frame's edge is unmeasured
  const int k = kMeasurableErodePx;
  Gray8 rows(width, height), e(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      std::uint8_t v = 1;
      for (int dx = -k; dx <= k && v; ++dx) v = x + dx >= 0 && x + dx < width && m.at(x + dx, y);
      rows.at(x, y) = v;
    }
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      std::uint8_t v = 1;
      for (int dy = -k; dy <= k && v; ++dy) v = y + dy >= 0 && y + dy < height && rows.at(x, y + dy);
      e.at(x, y) = v;
    }
  return e;
}

double set_fraction(const Gray8& mask) {
  if (mask.empty()) return 0;
  long n = 0;
  for (int y = 0; y < mask.height(); ++y)
    for (int x = 0; x < mask.width(); ++x) n += mask.at(x, y) ? 1 : 0;
  return static_cast<double>(n) / (static_cast<double>(mask.width()) * mask.height());
}

}  // namespace sw::core

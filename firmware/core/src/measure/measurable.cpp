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
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      std::uint8_t ok = x >= b && y >= b && x < width - b && y < height - b;
      if (ok && !cov.empty()) ok = cov.outside_left.at(x, y) == 0;
      if (ok) {
        // n . (z ray) = c + h: the depth along this ray of the plane at height h
        const Eigen::Vector3d ray((x - rect.cx) / rect.f, (y - rect.cy) / rect.f, 1.0);
        const double nr = reference.n.dot(ray);
        const double z_near = (reference.c + range.above_m) / nr, z_far = (reference.c - range.below_m) / nr;
        ok = z_near > 0 && z_far > 0 && right_sees(cov, width, y, x - fb / z_near) &&
             right_sees(cov, width, y, x - fb / z_far);
      }
      m.at(x, y) = ok;
    }
  // erode (square window of 2 k + 1), so no pixel next to the unmeasured area counts
  Gray8 e(width, height);
  const int k = kMeasurableErodePx;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      bool all = true;
      for (int dy = -k; dy <= k && all; ++dy)
        for (int dx = -k; dx <= k && all; ++dx) {
          const int xx = x + dx, yy = y + dy;
          all = xx >= 0 && yy >= 0 && xx < width && yy < height && m.at(xx, yy);
        }
      e.at(x, y) = all;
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

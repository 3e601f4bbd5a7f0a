#include "sw/core/measure/zero_change.hpp"

#include <cmath>

#include "sw/core/error.hpp"

namespace sw::core {

// A pixel's viewing pyramid cuts the plane z = Z in a square of side Z / f,
// so the slice between depths z0 < z1 holds (z1^3 - z0^3) / (3 f^2).
ZeroChange zero_change(const Rectification& rect, const Disparity& old_tare, const Disparity& candidate,
                       double work_height_fraction) {
  if (old_tare.width() != candidate.width() || old_tare.height() != candidate.height())
    throw Error(ErrorCode::kSizeMismatch, "the candidate tare and the tare in force differ in size");
  const double fb = rect.f * rect.baseline, k = 1.0 / (3.0 * rect.f * rect.f);
  const double near = 1.0 - work_height_fraction, near3 = near * near * near;
  ZeroChange z;
  long known_old = 0, known_both = 0;
  for (int y = 0; y < old_tare.height(); ++y)
    for (int x = 0; x < old_tare.width(); ++x) {
      const float a = old_tare.at(x, y), b = candidate.at(x, y);
      if (!std::isfinite(a) || a <= 0) continue;
      ++known_old;
      const double z_old = fb / a, z_old3 = z_old * z_old * z_old;
      z.working_m3 += k * z_old3 * (1.0 - near3);
      if (!std::isfinite(b) || b <= 0) continue;
      ++known_both;
      const double z_new = fb / b;
      const double slice = k * (z_old3 - z_new * z_new * z_new);  // > 0: the candidate is nearer, material added
      (slice > 0 ? z.added_m3 : z.removed_m3) += std::abs(slice);
    }
  z.net_m3 = z.added_m3 - z.removed_m3;
  z.compared_fraction = known_old ? static_cast<double>(known_both) / static_cast<double>(known_old) : 0.0;
  return z;
}

}  // namespace sw::core

// row_scan.hpp, written once with Highway: a vector of disparities at a
// time, compared with +inf in absolute value, the first lane that is not
// below it found without a branch per pixel.
#include "stereo/row_scan.hpp"

#include <cmath>

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "stereo/row_scan.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#if HWY_ONCE
namespace sw::core::row_scan {
int next_invalid_scalar(const float* row, int from, int w) {
  int x = from;
  while (x < w && std::isfinite(row[x])) ++x;
  return x;
}
int next_valid_scalar(const float* row, int from, int w) {
  int x = from;
  while (x < w && !std::isfinite(row[x])) ++x;
  return x;
}
}  // namespace sw::core::row_scan
#endif

HWY_BEFORE_NAMESPACE();
namespace sw::core::row_scan::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// The first x in [from, w) whose finiteness is kFinite, else w.
template <bool kFinite>
HWY_INLINE int NextWhere(const float* row, int from, int w) {
  const hn::ScalableTag<float> df;
  const int N = static_cast<int>(hn::Lanes(df));
  const auto inf = hn::Set(df, HUGE_VALF);
  int x = from;
  for (; x + N <= w; x += N) {
    // finite: |v| < inf (NaN compares false, so it counts as invalid)
    const auto finite = hn::Lt(hn::Abs(hn::LoadU(df, row + x)), inf);
    const intptr_t i = hn::FindFirstTrue(df, kFinite ? finite : hn::Not(finite));
    if (i >= 0) return x + static_cast<int>(i);
  }
  return kFinite ? next_valid_scalar(row, x, w) : next_invalid_scalar(row, x, w);
}

int NextInvalid(const float* row, int from, int w) { return NextWhere<false>(row, from, w); }
int NextValid(const float* row, int from, int w) { return NextWhere<true>(row, from, w); }

}  // namespace sw::core::row_scan::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace sw::core::row_scan {
HWY_EXPORT(NextInvalid);
HWY_EXPORT(NextValid);
int next_invalid(const float* row, int from, int w) { return HWY_DYNAMIC_DISPATCH(NextInvalid)(row, from, w); }
int next_valid(const float* row, int from, int w) { return HWY_DYNAMIC_DISPATCH(NextValid)(row, from, w); }
}  // namespace sw::core::row_scan
#endif

// windows_rows.hpp's parent step, written once with Highway. Each lane
// computes all three cases of its parent (a valid neighbourhood, only a
// valid wider one, none) and keeps the one that applies: the scalar loop's
// branches were mispredicted wherever valid and invalid parents mix, and
// its floor and ceil were library-free but long sequences on baseline x86.
#include "stereo/windows_rows.hpp"

#include <algorithm>
#include <cmath>

#include "stereo/kernels.hpp"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "stereo/windows_rows.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#if HWY_ONCE
namespace sw::core::windows_rows {
using kern::kUnit;

void parent_windows_scalar(const float* mn, const float* mx, const float* own, const float* wmn, const float* wmx,
                           int x0, int x1, const Rule& r, std::int16_t* lo_out, std::uint8_t* ch_out) {
  for (int x = x0; x < x1; ++x) {
    int lo, span;
    if (std::isfinite(mn[x])) {
      lo = static_cast<int>(std::floor(2.0f * mn[x])) - r.margin;
      const int hi = static_cast<int>(std::ceil(2.0f * mx[x])) + r.margin;
      span = hi - lo + 1;
      if (span > r.widest) {
        // A discontinuity wider than the cap: centre on the parent's own
        // estimate when it has one, else keep the near (background) side.
        if (std::isfinite(own[x])) lo = static_cast<int>(std::floor(2.0f * own[x])) - r.widest / 2;
        span = r.widest;
      }
    } else if (std::isfinite(wmn[x])) {
      lo = static_cast<int>(std::floor(2.0f * wmn[x])) - r.margin;
      span = std::min(r.widest, static_cast<int>(std::ceil(2.0f * wmx[x])) + r.margin - lo + 1);
    } else {
      lo = r.lo_min;
      span = std::min(r.widest, r.full);
    }
    if (r.full <= r.widest && span >= r.full) {
      lo = r.lo_min;
      span = r.full;
    }
    const int c = std::max(units_for(span), r.narrowest / kUnit);
    // keep the window inside the valid range where it fits
    lo_out[x] = static_cast<std::int16_t>(std::clamp(lo, r.lo_min, std::max(r.lo_min, r.hi_max + 1 - c * kUnit)));
    ch_out[x] = static_cast<std::uint8_t>(c);
  }
}

}  // namespace sw::core::windows_rows
#endif  // HWY_ONCE

HWY_BEFORE_NAMESPACE();
namespace sw::core::windows_rows::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;
using kern::kUnit;
static_assert(kUnit == 8, "the shifts by 3 below divide and multiply by kUnit");

void ParentWindows(const float* mn, const float* mx, const float* own, const float* wmn, const float* wmx, int n,
                   const Rule& r, std::int16_t* lo_out, std::uint8_t* ch_out) {
  const hn::ScalableTag<float> df;
  const hn::RebindToSigned<decltype(df)> di;
  const hn::Rebind<std::int16_t, decltype(di)> d16;
  const hn::Rebind<std::uint8_t, decltype(di)> d8;
  const int N = static_cast<int>(hn::Lanes(df));
  const auto two = hn::Set(df, 2.0f), inf = hn::Set(df, HUGE_VALF);
  const auto margin = hn::Set(di, r.margin), one = hn::Set(di, 1), widest = hn::Set(di, r.widest);
  const auto half_widest = hn::Set(di, r.widest / 2), lo_min = hn::Set(di, r.lo_min), full = hn::Set(di, r.full);
  const auto capped_full = hn::Set(di, std::min(r.widest, r.full)), hi_end = hn::Set(di, r.hi_max + 1);
  const auto unit_less_1 = hn::Set(di, kUnit - 1);
  const auto narrowest_units = hn::Set(di, std::max(1, r.narrowest / kUnit));
  const bool full_fits = r.full <= r.widest;
  // x < +inf for x finite or -inf; the bounds' mins are never -inf
  auto finite = [&](hn::Vec<decltype(df)> v) { return hn::RebindMask(di, hn::Lt(hn::Abs(v), inf)); };
  auto floor2 = [&](const float* p, int x) { return hn::ConvertTo(di, hn::Floor(hn::Mul(two, hn::LoadU(df, p + x)))); };
  auto ceil2 = [&](const float* p, int x) { return hn::ConvertTo(di, hn::Ceil(hn::Mul(two, hn::LoadU(df, p + x)))); };
  int x = 0;
  for (; x + N <= n; x += N) {
    // a valid neighbourhood
    auto lo1 = hn::Sub(floor2(mn, x), margin);
    auto span1 = hn::Add(hn::Sub(hn::Add(ceil2(mx, x), margin), lo1), one);
    const auto over = hn::Gt(span1, widest);
    lo1 = hn::IfThenElse(hn::And(over, finite(hn::LoadU(df, own + x))), hn::Sub(floor2(own, x), half_widest), lo1);
    span1 = hn::IfThenElse(over, widest, span1);
    // only a valid wider neighbourhood
    const auto lo2 = hn::Sub(floor2(wmn, x), margin);
    const auto span2 = hn::Min(widest, hn::Add(hn::Sub(hn::Add(ceil2(wmx, x), margin), lo2), one));
    const auto near = finite(hn::LoadU(df, mn + x)), wide = finite(hn::LoadU(df, wmn + x));
    auto lo = hn::IfThenElse(near, lo1, hn::IfThenElse(wide, lo2, lo_min));
    auto span = hn::IfThenElse(near, span1, hn::IfThenElse(wide, span2, capped_full));
    if (full_fits) {
      const auto whole = hn::Gt(span, hn::Sub(full, one));  // span >= full
      lo = hn::IfThenElse(whole, lo_min, lo);
      span = hn::IfThenElse(whole, full, span);
    }
    // (span + 7) / 8 for span >= 1; for span <= 0 both give at most 0
    const auto c = hn::Max(narrowest_units, hn::ShiftRight<3>(hn::Add(span, unit_less_1)));
    const auto hi_lim = hn::Max(lo_min, hn::Sub(hi_end, hn::ShiftLeft<3>(c)));
    hn::StoreU(hn::DemoteTo(d16, hn::Min(hn::Max(lo, lo_min), hi_lim)), d16, lo_out + x);
    hn::StoreU(hn::DemoteTo(d8, c), d8, ch_out + x);
  }
  parent_windows_scalar(mn, mx, own, wmn, wmx, x, n, r, lo_out, ch_out);
}

}  // namespace sw::core::windows_rows::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace sw::core::windows_rows {
HWY_EXPORT(ParentWindows);
void parent_windows(const float* mn, const float* mx, const float* own, const float* wmn, const float* wmx, int n,
                    const Rule& r, std::int16_t* lo, std::uint8_t* ch) {
  HWY_DYNAMIC_DISPATCH(ParentWindows)(mn, mx, own, wmn, wmx, n, r, lo, ch);
}
}  // namespace sw::core::windows_rows
#endif

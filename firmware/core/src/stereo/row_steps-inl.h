// The per-row steps both sweeps share (Highway "-inl.h" idiom): the matching
// costs of a row's windows, and the selection of a row's winners. Used by
// the general sweep (sgm.cpp) and the slot sweep (sweep16.cpp).
#if defined(SW_STEREO_ROW_STEPS_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef SW_STEREO_ROW_STEPS_INL_H_
#undef SW_STEREO_ROW_STEPS_INL_H_
#else
#define SW_STEREO_ROW_STEPS_INL_H_
#endif

#include <cmath>
#include <cstdlib>
#include <limits>
#include <vector>

#include <hwy/highway.h>

#include "stereo/kernels-inl.h"
#include "stereo/sgm_internal.hpp"
#include "stereo/subpixel.hpp"

HWY_BEFORE_NAMESPACE();
namespace sw::core::detail::HWY_NAMESPACE {
namespace kn = sw::core::kern::HWY_NAMESPACE;

// The matching costs of row y's windows into `cost` (laid out like the
// volume row). rrev0/rrev1 (length >= W + max_disp + max_width + 2 chunks)
// receive the right census codes of the row reversed, rrev[j] =
// right(W-1-j), so the codes of disparities lo, lo+1, ... of pixel x are
// consecutive from j = W-1-x+lo; past the image (x - d < 0) the lanes are
// invalid anyway.
HWY_INLINE void RowCosts(const SweepContext& c, int y, std::vector<std::uint32_t>& rrev0,
                         std::vector<std::uint32_t>& rrev1, std::uint16_t* cost) {
  const DisparityWindows& win = *c.win;
  const int W = win.width, words = c.cl->words;
  const std::uint32_t* cr0 = c.cr->w[0].row(y);
  const std::uint32_t* cr1 = words == 2 ? c.cr->w[1].row(y) : nullptr;
  for (int x = 0; x < W; ++x) {
    rrev0[static_cast<std::size_t>(W - 1 - x)] = cr0[x];
    if (cr1) rrev1[static_cast<std::size_t>(W - 1 - x)] = cr1[x];
  }
  const std::uint32_t* cl0 = c.cl->w[0].row(y);
  const std::uint32_t* cl1 = words == 2 ? c.cl->w[1].row(y) : nullptr;
  const std::size_t row0 = win.offset[win.index(0, y)];
  for (int x = 0; x < W; ++x) {
    const std::size_t i = win.index(x, y);
    const int lo = win.lo[i], w = win.w(i);
    int b, e;
    valid_lanes(win, x, lo, w, b, e);
    const std::size_t j = static_cast<std::size_t>(W - 1 - x + lo);
    kn::CostWindow(rrev0.data() + j, rrev1.data() + j, cl0[x], cl1 ? cl1[x] : 0, words, w, b, e,
                   cost + (win.offset[i] - row0));
  }
}

// Winners of row y from the sums a (first sweep) + b (second), the
// right-view winners from the same sums, and the left-right check.
HWY_INLINE void SelectRow(const SweepContext& c, int y, const std::uint16_t* a, const std::uint16_t* b,
               std::vector<int>& dint, std::vector<std::uint16_t>& best_r, std::vector<std::uint16_t>& disp_r) {
  const DisparityWindows& win = *c.win;
  const int W = win.width;
  const std::size_t row0 = win.offset[win.index(0, y)];
  const float inf = std::numeric_limits<float>::infinity();
  const auto uniq = static_cast<unsigned>(100 - c.p->uniqueness);
  std::fill(best_r.begin(), best_r.end(), kern::kInf);
  std::fill(disp_r.begin(), disp_r.end(), kern::kInf);
  float* out = c.out->row(y);
  for (int x = 0; x < W; ++x) {
    const std::size_t i = win.index(x, y);
    const int lo = win.lo[i], w = win.w(i);
    int bg, en;
    valid_lanes(win, x, lo, w, bg, en);
    const std::uint16_t* sa = a + (win.offset[i] - row0);
    const std::uint16_t* sb = b + (win.offset[i] - row0);
    dint[static_cast<std::size_t>(x)] = -1;
    out[x] = inf;
    if (bg >= en) continue;
    // reversed right-view arrays (j = W-1-xr), padded past xr < 0
    const std::size_t j0 = static_cast<std::size_t>(W - 1 - x + lo);
    kern::Winner wn;
    if (w == kern::kChunk && bg == 0 && en == kern::kChunk) {
      // the common case: one load of the sums for both views
      wn = kn::SelectFull16(sa, sb, lo, best_r.data() + j0, disp_r.data() + j0);
    } else {
      kn::RightMin(sa, sb, w, bg, en, lo, best_r.data() + j0, disp_r.data() + j0);
      wn = kn::SelectWinner(sa, sb, w, bg, en);
    }
    if (wn.index < 0) continue;
    if (wn.second != kern::kInf && 100u * wn.best > uniq * wn.second) continue;
    const int k = wn.index;
    float frac = 0.0f;
    if (k - 1 >= bg && k + 1 < en)
      frac = subpixel_offset(c.p->fit, sa[k - 1] + sb[k - 1], sa[k] + sb[k], sa[k + 1] + sb[k + 1]);
    dint[static_cast<std::size_t>(x)] = lo + k;
    out[x] = static_cast<float>(lo + k) + frac;
  }
  for (int x = 0; x < W; ++x) {
    const int d = dint[static_cast<std::size_t>(x)];
    if (d < 0) continue;
    const int dr = disp_r[static_cast<std::size_t>(W - 1 - (x - d))];
    if (dr == kern::kInf || std::abs(dr - d) > c.p->lr_tolerance) out[x] = inf;
  }
}

}  // namespace sw::core::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // SW_STEREO_ROW_STEPS_INL_H_

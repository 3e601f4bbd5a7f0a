// The per-row steps both sweeps share (Highway "-inl.h" idiom): the matching
// costs of a row's windows, and the selection of a row's winners. Used by
// the general sweep (sgm.cpp) and the slot sweep (slot_sweep.cpp).
#if defined(SW_STEREO_ROW_STEPS_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef SW_STEREO_ROW_STEPS_INL_H_
#undef SW_STEREO_ROW_STEPS_INL_H_
#else
#define SW_STEREO_ROW_STEPS_INL_H_
#endif

#include <cmath>
#include <cstdlib>
#include <limits>
#include <thread>
#include <vector>

#include <hwy/highway.h>

#include "stereo/decide.hpp"
#include "stereo/kernels-inl.h"
#include "stereo/sgm_internal.hpp"

HWY_BEFORE_NAMESPACE();
namespace sw::core::detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;
namespace kn = sw::core::kern::HWY_NAMESPACE;

// The right census codes of row y reversed into rrev (see RowCosts).
HWY_INLINE void ReverseRow(const std::uint32_t* codes, int W, std::uint32_t* rrev) {
  const hn::ScalableTag<std::uint32_t> d;
  const int N = static_cast<int>(hn::Lanes(d));
  int x = 0;
  for (; x + N <= W; x += N) hn::StoreU(hn::Reverse(d, hn::LoadU(d, codes + x)), d, rrev + (W - x - N));
  for (; x < W; ++x) rrev[W - 1 - x] = codes[x];
}

HWY_INLINE void ReverseRows(const SweepContext& c, int y, std::vector<std::uint32_t>& rrev0,
                            std::vector<std::uint32_t>& rrev1) {
  const int W = c.win->width;
  ReverseRow(c.cr->w[0].row(y), W, rrev0.data());
  if (c.cl->words == 2) ReverseRow(c.cr->w[1].row(y), W, rrev1.data());
}

// The matching costs of row y's windows into `cost` (laid out like the
// volume row). rrev0/rrev1 (length >= W + max_disp + max_width + 2 chunks)
// receive the right census codes of the row reversed, rrev[j] =
// right(W-1-j), so the codes of disparities lo, lo+1, ... of pixel x are
// consecutive from j = W-1-x+lo; past the image (x - d < 0) the lanes are
// invalid anyway. kWidth (a slot width, see slot_width, else 0): every
// window of the level is that many lanes wide (the slot sweep's levels),
// so pixel x's costs are at kWidth x, no width or offset is read, and a
// window whose lanes are all candidates (all away from the left border and
// the range's ends) takes the kernel without a lane mask. kWords: census
// words per pixel, fixed at compile time.
template <int kWidth, int kWords>
HWY_INLINE void RowCostsOf(const SweepContext& c, int y, std::vector<std::uint32_t>& rrev0,
                           std::vector<std::uint32_t>& rrev1, std::uint16_t* cost) {
  const DisparityWindows& win = *c.win;
  const int W = win.width;
  ReverseRows(c, y, rrev0, rrev1);
  const std::uint32_t* cl0 = c.cl->w[0].row(y);
  const std::uint32_t* cl1 = kWords == 2 ? c.cl->w[1].row(y) : nullptr;
  // The row's arrays in locals: through the DisparityWindows they were
  // reloaded for every pixel, as the cost stores might alias them.
  const std::size_t i0 = win.index(0, y);
  const std::int16_t* lo_row = win.lo.data() + i0;
  const std::uint8_t* units_row = win.units.data() + i0;
  const std::size_t row0 = win.start(i0);
  const std::uint32_t* r0 = rrev0.data();
  const std::uint32_t* r1 = rrev1.data();
  const int min_disp = win.min_disp, max_disp = win.max_disp;
  constexpr int kC = kern::kChunk;
  for (int x = 0; x < W; ++x) {
    const int lo = lo_row[x];
    const std::size_t j = static_cast<std::size_t>(W - 1 - x + lo);
    const std::uint32_t left1 = kWords == 2 ? cl1[x] : 0;
    if constexpr (kWidth > 0) {
      std::uint16_t* out = cost + static_cast<std::size_t>(x) * kWidth;
      if (all_lanes_valid(min_disp, max_disp, x, lo, kWidth)) {
        if constexpr (kWidth < kC)
          kn::CostFull16<kWords, kWidth>(r0 + j, r1 + j, cl0[x], left1, out);
        else
          for (int k = 0; k < kWidth; k += kC) kn::CostFull16<kWords>(r0 + j + k, r1 + j + k, cl0[x], left1, out + k);
        continue;
      }
      int b, e;
      valid_lanes(min_disp, max_disp, x, lo, kWidth, b, e);
      kn::CostWindow(r0 + j, r1 + j, cl0[x], left1, kWords, kWidth, b, e, out);
    } else {
      const int w = kern::kUnit * units_row[x];
      int b, e;
      valid_lanes(min_disp, max_disp, x, lo, w, b, e);
      // (uniform widths other than the slots' have no offsets either: start())
      kn::CostWindow(r0 + j, r1 + j, cl0[x], left1, kWords, w, b, e,
                     cost + (win.start(i0 + static_cast<std::size_t>(x)) - row0));
    }
  }
}

template <int kWords>
HWY_INLINE void RowCostsWords(const SweepContext& c, int y, std::vector<std::uint32_t>& rrev0,
                              std::vector<std::uint32_t>& rrev1, std::uint16_t* cost) {
  switch (slot_width(*c.win)) {
    case 8: return RowCostsOf<8, kWords>(c, y, rrev0, rrev1, cost);
    case 16: return RowCostsOf<16, kWords>(c, y, rrev0, rrev1, cost);
    case 32: return RowCostsOf<32, kWords>(c, y, rrev0, rrev1, cost);
    case 48: return RowCostsOf<48, kWords>(c, y, rrev0, rrev1, cost);
    default: return RowCostsOf<0, kWords>(c, y, rrev0, rrev1, cost);
  }
}

HWY_INLINE void RowCosts(const SweepContext& c, int y, std::vector<std::uint32_t>& rrev0,
                         std::vector<std::uint32_t>& rrev1, std::uint16_t* cost) {
  if (c.cl->words == 2)
    RowCostsWords<2>(c, y, rrev0, rrev1, cost);
  else
    RowCostsWords<1>(c, y, rrev0, rrev1, cost);
}

// A selecting thread's scratch rows: the integer winners and the reversed
// right-view minima (padded past the image by a window).
//
// At full resolution (windows of 8 lanes) the right-view minima are kept
// in kBanks banks, pixel x writing bank x % kBanks: a pixel's
// read-modify-write of a window overlapping the previous pixel's by all but
// one lane waits for that store to complete (a store that cannot be
// forwarded to a load it only partly covers), and with one bank these
// waits chained every pixel of a row. The banks are merged before the
// left-right check (kern::merge_banks). (Measured, 1.6 MP, one thread: the
// full-resolution level -0.9 ms; at 16 lanes the merge costs more than the
// banks gain.)
inline constexpr int kBanks = 4;
template <int kWidth>
inline constexpr int kBanksOf = kWidth == kern::kUnit ? kBanks : 1;
struct SelectScratch {
  std::vector<int> dint;
  std::size_t len;  // of a bank
  std::vector<std::uint16_t> best_r, disp_r;
  SelectScratch(int width, int max_window)
      : dint(static_cast<std::size_t>(width)),
        len(static_cast<std::size_t>(width) + static_cast<std::size_t>(max_window) + kern::kChunk),
        best_r(kBanks * len),
        disp_r(best_r.size()) {}
};

// Winners of row y from its complete sums in the volume, the right-view
// winners from the same sums, and the left-right check. kWidth (a slot
// width, else 0): every window of the level is that many lanes wide (the
// slot sweep's levels), so pixel x's sums are at kWidth x and no width or
// offset is read per pixel.
template <int kWidth>
HWY_INLINE void SelectRowOf(const SweepContext& c, int y, SelectScratch& scratch) {
  const DisparityWindows& win = *c.win;
  const int W = win.width;
  std::vector<std::uint16_t>& best_r = scratch.best_r;
  std::vector<std::uint16_t>& disp_r = scratch.disp_r;
  // Everything the loop reads in locals: the int and float stores below
  // might alias the fields of win and c.p, which were reloaded per pixel.
  const std::size_t i0 = win.index(0, y);
  const std::int16_t* lo_row = win.lo.data() + i0;
  const std::uint8_t* units_row = win.units.data() + i0;
  const std::size_t row0 = win.start(i0);
  const SubpixelFit fit = c.p->fit;
  const int min_disp = win.min_disp, max_disp = win.max_disp;
  const int lr_tolerance = c.p->lr_tolerance;
  const float inf = std::numeric_limits<float>::infinity();
  const auto uniq = static_cast<unsigned>(100 - c.p->uniqueness);
  const std::size_t bank_len = scratch.len;
  std::fill_n(best_r.begin(), kBanksOf<kWidth> * bank_len, kern::kInf);
  std::fill_n(disp_r.begin(), kBanksOf<kWidth> * bank_len, kern::kInf);
  float* out = c.out->row(y);
  int* dint_row = scratch.dint.data();
  const std::uint16_t* a = c.volume + row0;
  std::uint16_t* best_row = best_r.data();
  std::uint16_t* disp_row = disp_r.data();
  constexpr int kC = kern::kChunk, kU = kern::kUnit;
  // reversed right-view arrays (j = W-1-xr), padded past xr < 0, in banks
  auto right_at = [&](int x, int lo) {
    return static_cast<std::size_t>(W - 1 - x + lo) + static_cast<std::size_t>(x % kBanksOf<kWidth>) * bank_len;
  };
  for (int x = 0; x < W;) {
#if HWY_TARGET != HWY_SCALAR && !HWY_HAVE_SCALABLE
    if constexpr (kWidth == kU) {
      // Eight pixels whose windows are all candidates: their right views
      // one by one, their winners side by side (select_group8).
      bool group = x + 8 <= W;
      for (int i = 0; i < 8 && group; ++i) group = all_lanes_valid(min_disp, max_disp, x + i, lo_row[x + i], kU);
      if (group) {
        const std::uint16_t* sa = a + static_cast<std::size_t>(x) * kU;
        for (int i = 0; i < 8; ++i) {
          const std::size_t j0 = right_at(x + i, lo_row[x + i]);
          (void)kn::RightMinFull<kU>(sa + kU * i, lo_row[x + i], best_row + j0, disp_row + j0);
        }
        kn::SelectGroup8(sa, lo_row + x, fit, uniq, dint_row + x, out + x);
        x += 8;
        continue;
      }
    }
#endif
    const int lo = lo_row[x];
    int w, bg, en;
    const std::uint16_t* sa;
    bool full;
    if constexpr (kWidth > 0) {
      w = kWidth;
      sa = a + static_cast<std::size_t>(x) * static_cast<std::size_t>(w);
      const bool all = all_lanes_valid(min_disp, max_disp, x, lo, w);
      full = (kWidth == kC || kWidth == kU) && all;  // SelectFull's case
      if (all) {
        bg = 0;
        en = w;
      } else {
        valid_lanes(min_disp, max_disp, x, lo, w, bg, en);
      }
    } else {
      w = kU * units_row[x];
      sa = a + (win.start(i0 + static_cast<std::size_t>(x)) - row0);
      valid_lanes(min_disp, max_disp, x, lo, w, bg, en);
      full = (w == kC || w == kU) && bg == 0 && en == w;
    }
    kern::Decision r{-1, inf};  // invalid unless a unique winner is found
    if (bg < en) {
      const std::size_t j0 = right_at(x, lo);
      kern::Winner wn;
      if (full) {
        // the common case: one load of the sums for both views
        if constexpr (kWidth == kU)
          wn = kn::SelectFull8(sa, lo, best_row + j0, disp_row + j0);
        else if constexpr (kWidth == kC)
          wn = kn::SelectFull16(sa, lo, best_row + j0, disp_row + j0);
        else
          wn = w == kU ? kn::SelectFull8(sa, lo, best_row + j0, disp_row + j0)
                       : kn::SelectFull16(sa, lo, best_row + j0, disp_row + j0);
      } else {
        kn::RightMin(sa, w, bg, en, lo, best_row + j0, disp_row + j0);
        wn = kn::SelectWinner(sa, w, bg, en);
      }
      r = kern::decide(wn, sa, lo, bg, en, fit, uniq);
    }
    dint_row[x] = r.d;
    out[x] = r.v;
    ++x;
  }
  if (kBanksOf<kWidth> > 1) kn::MergeBanks(best_r.data(), disp_r.data(), bank_len, kBanksOf<kWidth>);
  for (int x = 0; x < W; ++x) {
    const int d = dint_row[x];
    if (d < 0) continue;
    const int dr = disp_row[W - 1 - (x - d)];
    if (dr == kern::kInf || std::abs(dr - d) > lr_tolerance) out[x] = inf;
  }
}

HWY_INLINE void SelectRow(const SweepContext& c, int y, SelectScratch& scratch) {
  switch (slot_width(*c.win)) {
    case 8: return SelectRowOf<8>(c, y, scratch);
    case 16: return SelectRowOf<16>(c, y, scratch);
    case 32: return SelectRowOf<32>(c, y, scratch);
    case 48: return SelectRowOf<48>(c, y, scratch);
    default: return SelectRowOf<0>(c, y, scratch);
  }
}

// The volume row is far from the cache: the first sweep to reach a row
// writes it, the second adds its sums into it after the row (FinishRow).
// Each sweep fetches it while its paths are computed, one 64-byte line at a
// time: the first ahead of its stores and for writing. (Measured: the
// second sweep's add and selection took ~5 TSC cycles a pixel less, the
// first's paths ~2.5.) vrow: the row's sums, kWidth lanes a pixel.
template <int kWidth>
HWY_INLINE void PrefetchVolume(const std::uint16_t* vrow, int x, int dir, int W, bool first) {
  constexpr int kAhead = 32;                                       // pixels
  constexpr int kPixelsPerLine = kWidth >= 32 ? 1 : 32 / kWidth;  // a line holds 32 sums
  if ((x & (kPixelsPerLine - 1)) != 0) return;
  if (!first)
    __builtin_prefetch(vrow + static_cast<std::size_t>(x) * kWidth, 0);
  else if (const int xa = x + dir * kAhead; xa >= 0 && xa < W)
    __builtin_prefetch(vrow + static_cast<std::size_t>(xa) * kWidth, 1);
}

// Sweep k has row y's sums (see SweepContext). The first sweep to get here
// has them in the volume already; the second adds its own `sums` (n lanes)
// in and queues the row. Then this thread may select a queued row (see
// SelectQueue), while the row is likely still in its cache.
HWY_INLINE void FinishRow(const SweepContext& c, int k, int y, bool first, const std::uint16_t* sums, std::size_t n,
                          SelectScratch& scratch) {
  if (first) {
    (*c.stored)[static_cast<std::size_t>(y)].store(1, std::memory_order_release);
  } else {
    while ((*c.stored)[static_cast<std::size_t>(y)].load(std::memory_order_acquire) == 0) std::this_thread::yield();
    // a + b never exceeds 16 bits (the parameters bound it): a plain add.
    // (Not for a window without candidates, whose sums are +inf: they may
    // wrap, and are never read.)
    const hn::ScalableTag<std::uint16_t> d;
    const std::size_t N = hn::Lanes(d);
    std::uint16_t* v = c.volume + c.win->start(c.win->index(0, y));
    std::size_t i = 0;
    for (; i + N <= n; i += N) hn::StoreU(hn::Add(hn::LoadU(d, v + i), hn::LoadU(d, sums + i)), d, v + i);
    for (; i < n; ++i) v[i] = static_cast<std::uint16_t>(v[i] + sums[i]);
    c.queue->push(y);
  }
  if (int q; c.queue->row_swept_and_select(k) && c.queue->pop(q)) SelectRow(c, q, scratch);
}

// After a sweep (or on a worker beyond the two sweeps): select queued rows
// until no more can come.
HWY_INLINE void DrainSelections(const SweepContext& c, SelectScratch& scratch) {
  c.queue->drain([&](int y) { SelectRow(c, y, scratch); });
}

}  // namespace sw::core::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // SW_STEREO_ROW_STEPS_INL_H_

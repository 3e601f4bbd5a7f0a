// Per-target body of the slot sweep (Highway "-inl.h" idiom), compiled in
// two translation units so that the two cores of a build share it:
// slot_sweep.cpp instantiates the widths of the finer levels (8, 16),
// slot_sweep_coarse.cpp those of a coarsest level (32, 48).
// Semi-global aggregation for a level whose windows are all 8, 16, 32 or
// 48 lanes wide: every finer level with the default WindowParams (8), and a
// coarsest level whose whole range fits 48 disparities (0..255 at 1/8 is
// 0..31, 32; a range of 0..383 takes 48). It computes exactly what the
// general sweep of sgm.cpp computes (tests/unit/test_matcher.cpp holds the
// two together bit for bit); only the bookkeeping differs. Every path
// entry has a fixed slot in its row buffer with +inf on both sides, written
// once; a pixel's volume offset is its window width x its index; and a
// pixel looks up nothing but its predecessors' first disparities and
// minima.
#if defined(SW_STEREO_SLOT_SWEEP_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef SW_STEREO_SLOT_SWEEP_INL_H_
#undef SW_STEREO_SLOT_SWEEP_INL_H_
#else
#define SW_STEREO_SLOT_SWEEP_INL_H_
#endif

#include <algorithm>
#include <atomic>
#include <iterator>
#include <thread>
#include <utility>
#include <vector>

#include <hwy/highway.h>

#include "stereo/kernels-inl.h"
#include "stereo/row_steps-inl.h"
#include "stereo/sgm_internal.hpp"

HWY_BEFORE_NAMESPACE();
namespace sw::core::detail::HWY_NAMESPACE {
namespace kn = sw::core::kern::HWY_NAMESPACE;
using kern::kChunk;
using kern::kInf;

// One path's entries for one image row, windows kWidth lanes wide: pixel
// x's values at kChunk + kSlot * x, with kChunk lanes of +inf between
// neighbours and at both ends. Values are only ever written to their
// slots, so the pads stay +inf and a neighbour read at a shift |s| < kChunk
// needs no copy.
template <int kWidth>
struct SlotRow {
  static constexpr int kSlot = kWidth + kChunk;
  std::vector<std::uint16_t> buf;
  std::vector<std::uint16_t> min;  // per pixel: min over its entry
  explicit SlotRow(int width)
      : buf(static_cast<std::size_t>(kSlot) * static_cast<std::size_t>(width) + kChunk, kInf),
        min(static_cast<std::size_t>(width)) {}
  std::uint16_t* values(int x) { return buf.data() + kChunk + static_cast<std::size_t>(kSlot) * static_cast<std::size_t>(x); }
};

// The predecessor's values seen from a window `shift` disparities higher,
// for a shift too wide for the pads: copied into t with +inf around them.
template <int kWidth>
const std::uint16_t* FarEntry(const std::uint16_t* lq, int shift, std::uint16_t* t) {
  for (int u = -1; u <= kWidth; ++u) {
    const int idx = shift + u;
    t[u + 1] = idx >= 0 && idx < kWidth ? lq[idx] : kInf;
  }
  return t + 1;
}

template <int kPaths, int kWidth>
void SweepRows(const SweepContext& c, int dir) {
  const DisparityWindows& win = *c.win;
  const int W = win.width, H = win.height;
  const Step* steps = kPaths == 4 ? kForward8.data() : kForward4.data();
  const auto p1 = static_cast<std::uint16_t>(c.p->p1);
  using Row = SlotRow<kWidth>;
  constexpr int kTmp = kWidth + 2 * kChunk;  // a far entry, +inf around it
  const std::size_t row_len = static_cast<std::size_t>(W) * kWidth;

  const std::size_t rlen = static_cast<std::size_t>(W) + win.max_disp + kWidth + 2 * kChunk;
  std::vector<std::uint32_t> rrev0(rlen, 0), rrev1(rlen, 0);
  std::vector<std::uint16_t> cost(row_len + kChunk), sums(row_len + kChunk);
  std::vector<std::uint16_t> tmp(static_cast<std::size_t>(kPaths) * kTmp);
  const std::vector<std::uint16_t> inf_entry(kTmp, kInf);
  const std::uint16_t* start_entry = inf_entry.data() + kChunk;  // path start: L = C
  SelectScratch scratch(W, kWidth);
  std::vector<Row> rows(static_cast<std::size_t>(2 * kPaths), Row(W));

  c.queue->sweep_started();
  const int y0 = dir > 0 ? 0 : H - 1, y1 = dir > 0 ? H : -1;
  const int x0 = dir > 0 ? 0 : W - 1, x1 = dir > 0 ? W : -1;
  for (int y = y0, parity = 0; y != y1; y += dir, parity ^= 1) {
    const std::size_t row0 = win.index(0, y) * kWidth;
    // The first sweep to reach a row writes its sums straight into the
    // volume; the second keeps its own and selects (see SweepContext).
    const bool first = (*c.claimed)[static_cast<std::size_t>(y)].exchange(1, std::memory_order_acq_rel) == 0;
    std::uint16_t* sum_row = first ? c.volume + row0 : sums.data();

    RowCosts(c, y, rrev0, rrev1, cost.data());
    const std::int16_t* lo_row = win.lo.data() + win.index(0, y);

    const std::uint8_t* img = c.left->row(y);
    const bool has_prev_row = y != y0;
    const std::uint8_t* img_prev = has_prev_row ? c.left->row(y - dir) : img;
    const std::int16_t* lo_prev = has_prev_row ? win.lo.data() + win.index(0, y - dir) : lo_row;
    Row* out_rows[kPaths];
    Row* pred_rows[kPaths];
    for (int k = 0; k < kPaths; ++k) {
      out_rows[k] = &rows[static_cast<std::size_t>(2 * k + parity)];
      // the horizontal path's predecessor is in the current row
      pred_rows[k] = k == 0 ? out_rows[k] : &rows[static_cast<std::size_t>(2 * k + (parity ^ 1))];
    }
    // Per-row bases, so the unrolled interior loop below reloads nothing.
    std::uint16_t* out_base[kPaths];
    std::uint16_t* out_min[kPaths];
    const std::uint16_t* pred_base[kPaths];
    const std::uint16_t* pred_min[kPaths];
    for (int k = 0; k < kPaths; ++k) {
      out_base[k] = out_rows[k]->values(0);
      out_min[k] = out_rows[k]->min.data();
      pred_base[k] = pred_rows[k]->values(0);
      pred_min[k] = pred_rows[k]->min.data();
    }
    const std::uint16_t* p2_table = c.p2_by_step();
    std::uint16_t* const vrow = c.volume + row0;
    for (int x = x0; x != x1; x += dir) {
      PrefetchVolume<kWidth>(vrow, x, dir, W, first);
      // Interior pixels (every predecessor inside the image): the paths are
      // set up by compile-time unrolled code; the borders take the loop.
      if (has_prev_row && x > 0 && x < W - 1) {
        const int lo = lo_row[x];
        const std::uint16_t* prev[kPaths];
        std::uint16_t minq[kPaths], p2[kPaths], mins[kPaths];
        std::uint16_t* out[kPaths];
        [&]<int... K>(std::integer_sequence<int, K...>) {
          ((void)[&] {
            constexpr bool row_path = K != 0;
            constexpr Step st = kPaths == 4 ? kForward8[K] : kForward4[K < 2 ? K : 0];
            const int px = x + dir * st.dx;
            const int shift = lo - (row_path ? lo_prev[px] : lo_row[px]);
            const std::uint16_t* lq = pred_base[K] + static_cast<std::size_t>(Row::kSlot) * static_cast<std::size_t>(px);
            prev[K] = static_cast<unsigned>(shift + kChunk - 1) <= 2u * (kChunk - 1)
                          ? lq + shift
                          : FarEntry<kWidth>(lq, shift, tmp.data() + static_cast<std::size_t>(K) * kTmp);
            minq[K] = pred_min[K][px];
            const int g = int{img[x]} - int{row_path ? img_prev[px] : img[px]};
            p2[K] = p2_table[g];
            out[K] = out_base[K] + static_cast<std::size_t>(Row::kSlot) * static_cast<std::size_t>(x);
          }(), ...);
        }(std::make_integer_sequence<int, kPaths>());
        kn::PixelPaths<kPaths>(cost.data() + static_cast<std::size_t>(x) * kWidth, prev, minq, p2, p1, kWidth, out,
                               mins, sum_row + static_cast<std::size_t>(x) * kWidth);
        for (int k = 0; k < kPaths; ++k) out_min[k][x] = mins[k];
        continue;
      }
      const int lo = lo_row[x];
      const std::uint16_t* prev[kPaths];
      std::uint16_t minq[kPaths], p2[kPaths], mins[kPaths];
      std::uint16_t* out[kPaths];
      for (int k = 0; k < kPaths; ++k) {
        out[k] = out_rows[k]->values(x);
        const int px = x + dir * steps[k].dx;
        const bool row_path = k != 0;
        if (px < 0 || px >= W || (row_path && !has_prev_row)) {
          prev[k] = start_entry;
          minq[k] = 0;
          p2[k] = 0;
          continue;
        }
        const int shift = lo - (row_path ? lo_prev[px] : lo_row[px]);
        const std::uint16_t* lq = pred_rows[k]->values(px);
        prev[k] = static_cast<unsigned>(shift + kChunk - 1) <= 2u * (kChunk - 1)
                      ? lq + shift
                      : FarEntry<kWidth>(lq, shift, tmp.data() + static_cast<std::size_t>(k) * kTmp);
        minq[k] = pred_rows[k]->min[static_cast<std::size_t>(px)];
        const int g = int{img[x]} - int{row_path ? img_prev[px] : img[px]};
        p2[k] = p2_table[g];
      }
      kn::PixelPaths<kPaths>(cost.data() + static_cast<std::size_t>(x) * kWidth, prev, minq, p2, p1, kWidth, out,
                             mins, sum_row + static_cast<std::size_t>(x) * kWidth);
      for (int k = 0; k < kPaths; ++k) out_rows[k]->min[static_cast<std::size_t>(x)] = mins[k];
    }
    FinishRow(c, dir > 0 ? 0 : 1, y, first, sums.data(), row_len, scratch);
  }
  c.queue->sweep_done();
  DrainSelections(c, scratch);
}

// The sweep for one slot width, 8 or 4 paths.
template <int kWidth>
void SweepWidth(const SweepContext& c, int dir) {
  if (c.p->paths == 8)
    SweepRows<4, kWidth>(c, dir);
  else
    SweepRows<2, kWidth>(c, dir);
}

}  // namespace sw::core::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // SW_STEREO_SLOT_SWEEP_INL_H_

// Semi-global aggregation with 8-bit path values, for levels whose windows
// are all 8 or 16 lanes wide (the full-resolution level, the levels between)
// with 8 paths, where the largest cost + 2 P2 stays below 255
// (byte_paths_apply). It gives the slot sweep's bits exactly
// (Matcher.ByteSweepGivesTheSlotSweepsBits); what differs is the layout:
// - a sweep's four paths are four groups of G bytes, stepped together by
//   kern::ByteStep (a vector of 32 bytes holds all four at G = 8 on x86);
// - the three paths from the previous row are stored skewed: pixel x's slot
//   holds the entries of x - 1, x and x + 1 of the row before, the
//   predecessors of its three row paths, so one load fetches them; the
//   horizontal path's predecessor is the previous pixel's result, kept in a
//   register;
// - window shifts are byte shuffles, lanes outside a predecessor's window
//   read +inf whatever the shift, and minq is the minimum of the loaded
//   entry: nothing but the entries is stored;
// - values are kept as headroom 255 - L, so that a shuffle's zero for an
//   index outside the window is +inf (ByteTables).
// Values of 255 stand for every value of 255 and more: where the bound holds,
// a candidate's path value is at most max cost + P2 and minq + P2 < 255, so
// such a value never wins a minimum, and a predecessor of all 255 (a window
// without candidates, or a path start) gives L = C as in 16 bits.
#include <algorithm>
#include <atomic>
#include <cstring>
#include <vector>

#include "sgm_internal.hpp"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "stereo/byte_sweep.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/aligned_allocator.h>
#include <hwy/highway.h>

#include "stereo/kernels-inl.h"
#include "stereo/byte_paths-inl.h"
#include "stereo/row_steps-inl.h"

HWY_BEFORE_NAMESPACE();
namespace sw::core::detail::HWY_NAMESPACE {
namespace kn = sw::core::kern::HWY_NAMESPACE;
using kern::kChunk;

bool BytePathsAvailable() { return kn::kHasBytePaths; }

#if HWY_TARGET != HWY_SCALAR
// Row y's 16-bit costs (kWidth = G lanes a pixel) as bytes of headroom
// (ByteTables): 255 - cost, 0 for everything from 255 up (kCostOutside,
// kInf).
HWY_INLINE void ByteCosts(const std::uint16_t* cost, std::size_t n, std::uint8_t* out) {
  const hn::ScalableTag<std::int16_t> di16;
  const hn::RebindToUnsigned<decltype(di16)> du16;
  const hn::Rebind<std::uint8_t, decltype(di16)> du8;
  const auto cap = hn::Set(du16, 255);
  const std::size_t N = hn::Lanes(di16);
  std::size_t i = 0;
  for (; i + N <= n; i += N)
    hn::StoreU(hn::Not(hn::DemoteTo(du8, hn::BitCast(di16, hn::Min(hn::LoadU(du16, cost + i), cap)))), du8, out + i);
  for (; i < n; ++i) out[i] = static_cast<std::uint8_t>(255 - std::min<int>(cost[i], 255));
}

template <int G>
void ByteRows(const SweepContext& c, int dir) {
  const DisparityWindows& win = *c.win;
  const int W = win.width, H = win.height;
  const kn::DN d;
  constexpr std::size_t kSlot = 4 * G;  // bytes: groups 0..2 used, 3 keeps slots aligned
  const std::size_t row_len = static_cast<std::size_t>(W) * G;
  const std::size_t rlen = static_cast<std::size_t>(W) + win.max_disp + G + 2 * kChunk;
  std::vector<std::uint32_t> rrev0(rlen, 0), rrev1(rlen, 0);
  std::vector<std::uint16_t> cost(row_len + kChunk), sums(row_len + kChunk);
  auto cost8 = hwy::AllocateAligned<std::uint8_t>(row_len + 64);
  // Two row buffers (this row, the previous one), each with a slot of +inf
  // before pixel 0 and after pixel W - 1: entries outside the image stay
  // +inf, since they are never written.
  const std::size_t buf_len = kSlot * (static_cast<std::size_t>(W) + 2);
  auto bufs = hwy::AllocateAligned<std::uint8_t>(2 * buf_len);
  std::memset(bufs.get(), 0, 2 * buf_len);  // headroom 0: +inf
  alignas(64) std::uint8_t step[kSlot];
  SelectScratch scratch(W, G);
  std::vector<std::uint32_t> shifts(static_cast<std::size_t>(W)), p2s(static_cast<std::size_t>(W));
  const std::uint16_t* p2_table = c.p2_by_step();
  const auto vp1 = hn::Set(d, static_cast<std::uint8_t>(c.p->p1));

  c.queue->sweep_started();
  const int y0 = dir > 0 ? 0 : H - 1, y1 = dir > 0 ? H : -1;
  const int x0 = dir > 0 ? 0 : W - 1, x1 = dir > 0 ? W : -1;
  for (int y = y0, parity = 0; y != y1; y += dir, parity ^= 1) {
    const std::size_t row0 = win.index(0, y) * G;
    const bool first = (*c.claimed)[static_cast<std::size_t>(y)].exchange(1, std::memory_order_acq_rel) == 0;
    std::uint16_t* sum_row = first ? c.volume + row0 : sums.data();
    // the costs: the other sweep's where it has stored them, else this
    // one's (stored for the other where it is first)
    std::atomic<std::uint8_t>* ready = c.costs != nullptr ? &(*c.costs_ready)[static_cast<std::size_t>(y)] : nullptr;
    const std::uint8_t* row_cost;
    if (ready != nullptr && !first && ready->load(std::memory_order_acquire) != 0) {
      row_cost = c.costs + row0;
    } else {
      std::uint8_t* dst = ready != nullptr && first ? c.costs + row0 : cost8.get();
      RowCosts(c, y, rrev0, rrev1, cost.data());
      ByteCosts(cost.data(), row_len, dst);
      if (ready != nullptr && first) ready->store(1, std::memory_order_release);
      row_cost = dst;
    }
    const std::int16_t* lo_row = win.lo.data() + win.index(0, y);
    const std::uint8_t* img = c.left->row(y);
    const bool has_prev_row = y != y0;
    const std::uint8_t* img_prev = has_prev_row ? c.left->row(y - dir) : img;
    const std::int16_t* lo_prev = has_prev_row ? win.lo.data() + win.index(0, y - dir) : lo_row;
    std::uint8_t* cur = bufs.get() + static_cast<std::size_t>(parity) * buf_len + kSlot;
    const std::uint8_t* prv = bufs.get() + static_cast<std::size_t>(parity ^ 1) * buf_len + kSlot;
    auto lprev = hn::Zero(d);  // +inf: the horizontal path starts at x0
    std::uint16_t* const vrow = c.volume + row0;
    kn::StepInputs(kern::StepRow{lo_row, lo_prev, img, img_prev, W, dir, has_prev_row}, p2_table, c.p2_formula,
                   shifts.data(), p2s.data());
    for (int x = x0; x != x1; x += dir) {
      PrefetchVolume<G>(vrow, x, dir, W, first);
      const auto xs = static_cast<std::size_t>(x);
      lprev = kn::BytePixel<G>(d, prv + kSlot * xs, lprev, shifts[xs], p2s[xs], vp1, row_cost + xs * G, step,
                                 sum_row + xs * G);
      // group j is read by pixel x + 1 - j of the next row (slot -1, before
      // pixel 0, is the buffer's leading kSlot: a signed offset)
      for (int j = 0; j < 3; ++j)
        std::memcpy(cur + static_cast<std::ptrdiff_t>(kSlot) * (x + 1 - j) + static_cast<std::ptrdiff_t>(j * G), step + j * G, G);
    }
    FinishRow(c, dir > 0 ? 0 : 1, y, first, sums.data(), row_len, scratch);
  }
  c.queue->sweep_done();
  DrainSelections(c, scratch);
}
#endif

void ByteSweep(const SweepContext& c, int dir) {
#if HWY_TARGET != HWY_SCALAR
  if (slot_width(*c.win) == 8)
    ByteRows<8>(c, dir);
  else
    ByteRows<16>(c, dir);
#else
  (void)c;
  (void)dir;
#endif
}

}  // namespace sw::core::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace sw::core::detail {
HWY_EXPORT(ByteSweep);
HWY_EXPORT(BytePathsAvailable);

void byte_sweep(const SweepContext& c, int dir) { HWY_DYNAMIC_DISPATCH(ByteSweep)(c, dir); }
}  // namespace sw::core::detail

namespace sw::core {
bool byte_paths_apply(const SgmParams& p, const DisparityWindows& win) {
  const int w = detail::slot_width(win);
  if (!p.slot_sweep || !p.byte_paths || p.paths != 8 || (w != 8 && w != 16)) return false;
  if (!HWY_DYNAMIC_DISPATCH(detail::BytePathsAvailable)()) return false;  // the scalar target
  // A census word costs at most 32; the adapted P2 is at most max(P1 + 1, P2).
  const int max_cost = 32 * (p.census == CensusWindow::k9x7 ? 2 : 1);
  const int max_p2 = std::max(p.p1 + 1, p.p2);
  return max_cost + 2 * max_p2 < 255;
}
}  // namespace sw::core
#endif

// Semi-global matching on per-pixel windows of any width (the general
// sweep), and the entry point that picks it or the slot sweep of
// slot_sweep.cpp. The sweep is compiled once per SIMD target (Highway
// foreach_target) and dispatched once per call, so the kernels of
// kernels-inl.h and the row steps of row_steps-inl.h inline into it.
#include "sw/core/stereo/sgm.hpp"

#include <algorithm>
#include <chrono>
#include <thread>

#include "sgm_internal.hpp"
#include "sw/core/error.hpp"
#include "sw/core/util/large_buffer.hpp"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "stereo/sgm.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "stereo/kernels-inl.h"
#include "stereo/row_steps-inl.h"

HWY_BEFORE_NAMESPACE();
namespace sw::core::detail::HWY_NAMESPACE {
namespace kn = sw::core::kern::HWY_NAMESPACE;
using kern::kInf;

void Sweep(const SweepContext& c, int dir) {
  const DisparityWindows& win = *c.win;
  const int W = win.width, H = win.height, maxw = win.max_width;
  const bool eight = c.p->paths == 8;
  const int npaths = eight ? 4 : 2;
  const Step* steps = eight ? kForward8.data() : kForward4.data();
  const auto p1 = static_cast<std::uint16_t>(c.p->p1);

  const std::size_t rlen = static_cast<std::size_t>(W) + win.max_disp + maxw + 2 * kern::kChunk;
  std::vector<std::uint32_t> rrev0(rlen, 0), rrev1(rlen, 0);
  std::size_t max_row = 0;
  for (int y = 0; y < H; ++y)
    max_row = std::max<std::size_t>(max_row, win.start(win.index(0, y) + W) - win.start(win.index(0, y)));
  std::vector<std::uint16_t> cost(max_row + kern::kChunk), sums(max_row + kern::kChunk);
  std::vector<std::vector<std::uint16_t>> tmp(4, std::vector<std::uint16_t>(static_cast<std::size_t>(maxw) + 2 * kern::kChunk));
  const std::vector<std::uint16_t> inf_entry(static_cast<std::size_t>(maxw) + 3 * kern::kChunk, kInf);
  SelectScratch scratch(W, maxw);

  // Row paths: two rows each (previous / current); horizontal: the current row.
  std::vector<PathRow> rows;
  for (int k = 0; k < 2 * npaths; ++k) rows.emplace_back(W, max_row);

  c.queue->sweep_started();
  const int y0 = dir > 0 ? 0 : H - 1, y1 = dir > 0 ? H : -1;
  const int x0 = dir > 0 ? 0 : W - 1, x1 = dir > 0 ? W : -1;
  for (int y = y0, parity = 0; y != y1; y += dir, parity ^= 1) {
    const std::size_t row0 = win.start(win.index(0, y));
    RowCosts(c, y, rrev0, rrev1, cost.data());
    for (int k = 0; k < npaths; ++k) rows[static_cast<std::size_t>(2 * k + parity)].start(win, y);
    const std::uint8_t* img = c.left->row(y);
    const bool has_prev_row = y != y0;
    const std::uint8_t* img_prev = has_prev_row ? c.left->row(y - dir) : img;
    const std::int16_t* lo_row = win.lo.data() + win.index(0, y);
    const std::int16_t* lo_prev = has_prev_row ? win.lo.data() + win.index(0, y - dir) : lo_row;
    const std::uint8_t* ch_row = win.units.data() + win.index(0, y);
    const std::uint8_t* ch_prev = has_prev_row ? win.units.data() + win.index(0, y - dir) : ch_row;
    const std::size_t i0 = win.index(0, y);
    PathRow* out_rows[4];
    PathRow* pred_rows[4];
    for (int k = 0; k < npaths; ++k) {
      out_rows[k] = &rows[static_cast<std::size_t>(2 * k + parity)];
      // the horizontal path's predecessor is in the current row
      pred_rows[k] = k == 0 ? out_rows[k] : &rows[static_cast<std::size_t>(2 * k + (parity ^ 1))];
    }
    const std::uint16_t* start_entry = inf_entry.data() + kern::kChunk;  // path start: L = C
    for (int x = x0; x != x1; x += dir) {
      const int lo = lo_row[x], w = kern::kUnit * ch_row[x];
      const std::uint16_t* prev[4];
      std::uint16_t minq[4], p2[4], mins[4];
      std::uint16_t* out[4];
      for (int k = 0; k < npaths; ++k) {
        const int px = x + dir * steps[k].dx;
        out[k] = out_rows[k]->entry(x);
        PathRow::set_pads(out[k], w);
        const bool row_path = k != 0;
        if (px < 0 || px >= W || (row_path && !has_prev_row)) {
          prev[k] = start_entry;
          minq[k] = 0;
          p2[k] = 0;
          continue;
        }
        const int wq = kern::kUnit * (row_path ? ch_prev[px] : ch_row[px]);
        const int shift = lo - (row_path ? lo_prev[px] : lo_row[px]);
        const std::uint16_t* lq = pred_rows[k]->entry(px);
        prev[k] = lq + shift;
        if (shift <= -kern::kEntryPad || shift + w + 1 > wq + kern::kEntryPad) {
          // a jump wider than the pads: copy the overlap into +inf
          std::uint16_t* t = tmp[static_cast<std::size_t>(k)].data();
          for (int u = -1; u <= w; ++u) {
            const int idx = shift + u;
            t[u + 1] = idx >= 0 && idx < wq ? lq[idx] : kInf;
          }
          prev[k] = t + 1;
        }
        minq[k] = pred_rows[k]->min[static_cast<std::size_t>(px)];
        const int g = int{img[x]} - int{row_path ? img_prev[px] : img[px]};
        p2[k] = c.p2_by_step()[g];
      }
      const std::size_t at = win.start(i0 + static_cast<std::size_t>(x)) - row0;
      std::uint16_t* sum_px = sums.data() + at;
      const std::uint16_t* cst = cost.data() + at;
      if (npaths == 4)
        kn::PixelPaths<4>(cst, prev, minq, p2, p1, w, out, mins, sum_px);
      else
        kn::PixelPaths<2>(cst, prev, minq, p2, p1, w, out, mins, sum_px);
      for (int k = 0; k < npaths; ++k) out_rows[k]->min[static_cast<std::size_t>(x)] = mins[k];
    }
    // Meet in the middle (see SweepContext).
    const std::size_t n = win.start(i0 + static_cast<std::size_t>(W)) - row0;
    const bool first = (*c.claimed)[static_cast<std::size_t>(y)].exchange(1, std::memory_order_acq_rel) == 0;
    if (first) std::copy_n(sums.data(), n, c.volume + row0);
    FinishRow(c, dir > 0 ? 0 : 1, y, first, sums.data(), n, scratch);
  }
  c.queue->sweep_done();
  DrainSelections(c, scratch);
}

// A worker beyond the two sweeps: selects rows as the sweeps complete them.
void Select(const SweepContext& c) {
  SelectScratch scratch(c.win->width, c.win->max_width);
  DrainSelections(c, scratch);
}

}  // namespace sw::core::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace sw::core {
namespace detail {
HWY_EXPORT(Sweep);
HWY_EXPORT(Select);
}  // namespace detail

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

}  // namespace

void validate(const SgmParams& p) {
  auto bad = [](const std::string& why) { throw Error(ErrorCode::kInvalidArgument, why); };
  if (p.paths != 8 && p.paths != 4) bad("paths must be 4 or 8");
  if (p.p1 < 1 || p.p1 > 1000) bad("P1 must be in 1..1000");
  // L <= C + P2 per path and C <= kCostOutside: 8 paths must stay below 2^16.
  const int p2_max = 65535 / 8 - kern::kCostOutside - 1;
  if (p.p2 < p.p1 || p.p2 > p2_max) bad("P2 must be in P1.." + std::to_string(p2_max));
  if (p.p2_gradient < 1) bad("p2_gradient must be >= 1");
  if (p.uniqueness < 0 || p.uniqueness > 99) bad("uniqueness must be in 0..99 percent");
  if (p.lr_tolerance < 0) bad("lr_tolerance must be >= 0");
}

Disparity sgm_match(const Gray8& left, const Gray8& right, const DisparityWindows& win, const SgmParams& p,
                    Executor& ex, StageTimes* times, SgmWorkspace* workspace, CensusPair* census_out) {
  validate(p);
  if (left.width() != right.width() || left.height() != right.height())
    throw Error(ErrorCode::kSizeMismatch, "left and right images differ in size");
  if (win.width != left.width() || win.height != left.height())
    throw Error(ErrorCode::kSizeMismatch, "disparity windows do not match the image size");
  auto t0 = Clock::now();

  CensusImage cl, cr;
  ex.run(2, [&](int k) { (k == 0 ? cl : cr) = census(k == 0 ? left : right, p.census); });
  if (times) times->emplace_back("census", ms_since(t0));

  detail::SweepContext c{&left, &cl, &cr, &win, &p, {}, nullptr, nullptr, nullptr, nullptr, nullptr, {}};
  kern::p2_table(p.p1, p.p2, p.adaptive_p2, p.p2_gradient, c.p2_of_step.data());
  c.p2_formula = kern::p2_formula(p.p1, p.p2, p.adaptive_p2, p.p2_gradient, c.p2_by_step());

  // Two sweeps, concurrently when there are two workers; they meet in the
  // middle, and each row is selected as soon as both have passed it, by
  // whichever thread is free (workers beyond two only select).
  t0 = Clock::now();
  SgmWorkspace local;
  SgmWorkspace& ws = workspace ? *workspace : local;
  if (ws.volume.size() < win.total() + kern::kChunk) ws.volume = LargeBuffer<std::uint16_t>(win.total() + kern::kChunk);
  std::vector<std::atomic<std::uint8_t>> claimed(static_cast<std::size_t>(win.height));
  std::vector<std::atomic<std::uint8_t>> stored(static_cast<std::size_t>(win.height));
  Disparity disp(win.width, win.height, PlaneInit::kPixelsWritten);  // SelectRow writes every pixel
  c.volume = ws.volume.data();
  c.claimed = &claimed;
  c.stored = &stored;
  c.out = &disp;
  const bool slots = p.slot_sweep && detail::slot_width(win) > 0;
  const bool bytes = byte_paths_apply(p, win);
  std::vector<std::atomic<std::uint8_t>> costs_ready(static_cast<std::size_t>(win.height));
  if (p.shared_costs && bytes) {
    if (ws.costs.size() < win.total() + kern::kChunk) ws.costs = LargeBuffer<std::uint8_t>(win.total() + kern::kChunk);
    c.costs = ws.costs.data();
    c.costs_ready = &costs_ready;
  }
  detail::SelectQueue queue(win.height);
  c.queue = &queue;
  ex.run(std::max(2, ex.concurrency()), [&](int k) {
    if (k >= 2)
      HWY_DYNAMIC_DISPATCH(detail::Select)(c);
    else if (bytes)
      detail::byte_sweep(c, k == 0 ? +1 : -1);
    else if (slots)
      detail::slot_sweep(c, k == 0 ? +1 : -1);
    else
      HWY_DYNAMIC_DISPATCH(detail::Sweep)(c, k == 0 ? +1 : -1);
  });
  if (times) times->emplace_back("aggregate+select", ms_since(t0));
  if (census_out) *census_out = {std::move(cl), std::move(cr)};
  return disp;
}

}  // namespace sw::core
#endif

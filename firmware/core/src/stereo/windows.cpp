#include "sw/core/stereo/windows.hpp"

#include <algorithm>
#include <limits>

#include "kernels.hpp"
#include "windows_rows.hpp"

namespace sw::core {
namespace {

constexpr int kUnit = kern::kUnit;

// The widest window, and where windows differ in width the prefix sums of
// the widths, by rows: each row's total, then the rows' starts, then each
// row's offsets (integers: the same on any executor).
void finish_offsets(DisparityWindows& w, Executor& ex) {
  const int W = w.width, H = w.height;
  const std::size_t n = static_cast<std::size_t>(W) * H;
  std::vector<std::uint32_t> row_total(static_cast<std::size_t>(H));
  std::vector<int> row_widest(static_cast<std::size_t>(H));
  parallel_ranges(ex, H, ex.concurrency(), [&](int y0, int y1) {
    for (int y = y0; y < y1; ++y) {
      std::uint32_t acc = 0;
      int widest = 0;
      for (std::size_t i = w.index(0, y), e = i + static_cast<std::size_t>(W); i < e; ++i) {
        acc += static_cast<std::uint32_t>(w.w(i));
        widest = std::max(widest, w.w(i));
      }
      row_total[static_cast<std::size_t>(y)] = acc;
      row_widest[static_cast<std::size_t>(y)] = widest;
    }
  });
  w.max_width = H > 0 ? *std::max_element(row_widest.begin(), row_widest.end()) : 0;
  std::uint64_t total = 0;
  for (std::uint32_t t : row_total) total += t;
  // every window as wide as the widest: pixel i starts at that width x i
  w.uniform_width = total == static_cast<std::uint64_t>(n) * static_cast<std::uint64_t>(w.max_width) ? w.max_width : 0;
  w.offset.clear();
  if (w.uniform_width > 0) return;
  w.offset.resize(n + 1);
  std::vector<std::uint32_t> row_start(static_cast<std::size_t>(H) + 1, 0);
  for (int y = 0; y < H; ++y) row_start[static_cast<std::size_t>(y) + 1] = row_start[static_cast<std::size_t>(y)] + row_total[static_cast<std::size_t>(y)];
  parallel_ranges(ex, H, ex.concurrency(), [&](int y0, int y1) {
    for (int y = y0; y < y1; ++y) {
      std::uint32_t acc = row_start[static_cast<std::size_t>(y)];
      std::uint32_t* off = w.offset.data() + w.index(0, y);
      const std::uint8_t* units = w.units.data() + w.index(0, y);
      for (int x = 0; x < W; ++x) {
        off[x] = acc;
        acc += static_cast<std::uint32_t>(kUnit) * units[x];
      }
    }
  });
  w.offset[n] = row_start[static_cast<std::size_t>(H)];
}

// Min and max of the valid (finite) coarse estimates over each coarse
// pixel's (2r+1)^2 neighbourhood (+inf / -inf where there is none), with
// separable filters over rows padded with the neutral values, so the loops
// vectorise. Min and max are exact: every architecture and executor gets
// the same bounds. +inf never lowers the min; for the max it is -inf.
void neighbourhood_bounds(const Disparity& coarse, int r, Executor& ex, UninitVector<float>& lo,
                          UninitVector<float>& hi) {
  const float inf = std::numeric_limits<float>::infinity();
  const int cw = coarse.width(), ch = coarse.height();
  const std::size_t n_c = static_cast<std::size_t>(cw) * ch;
  UninitVector<float> lo_h(n_c), hi_h(n_c);  // written in full below
  parallel_ranges(ex, ch, ex.concurrency(), [&](int ya, int yb) {
    std::vector<float> mn_pad(static_cast<std::size_t>(cw + 2 * r), inf), mx_pad(mn_pad.size(), -inf);
    for (int y = ya; y < yb; ++y) {
      const float* row = coarse.row(y);
      for (int x = 0; x < cw; ++x) {
        mn_pad[static_cast<std::size_t>(x + r)] = row[x];
        mx_pad[static_cast<std::size_t>(x + r)] = row[x] == inf ? -inf : row[x];
      }
      float* lo_r = lo_h.data() + static_cast<std::size_t>(y) * cw;
      float* hi_r = hi_h.data() + static_cast<std::size_t>(y) * cw;
      std::copy_n(mn_pad.data(), cw, lo_r);
      std::copy_n(mx_pad.data(), cw, hi_r);
      for (int k = 1; k <= 2 * r; ++k)
        for (int x = 0; x < cw; ++x) {
          lo_r[x] = std::min(lo_r[x], mn_pad[static_cast<std::size_t>(x + k)]);
          hi_r[x] = std::max(hi_r[x], mx_pad[static_cast<std::size_t>(x + k)]);
        }
    }
  });
  // sized, then written in full below, rows split over the executor (a
  // value-initialising resize was one more pass, on one thread)
  lo.resize(n_c);
  hi.resize(n_c);
  parallel_ranges(ex, ch, ex.concurrency(), [&](int ya, int yb) {
    for (int y = ya; y < yb; ++y) {
      float* lo_r = lo.data() + static_cast<std::size_t>(y) * cw;
      float* hi_r = hi.data() + static_cast<std::size_t>(y) * cw;
      const int y0 = std::max(0, y - r), y1 = std::min(ch - 1, y + r);
      std::copy_n(lo_h.data() + static_cast<std::size_t>(y0) * cw, cw, lo_r);
      std::copy_n(hi_h.data() + static_cast<std::size_t>(y0) * cw, cw, hi_r);
      for (int yy = y0 + 1; yy <= y1; ++yy) {
        const float* l = lo_h.data() + static_cast<std::size_t>(yy) * cw;
        const float* h = hi_h.data() + static_cast<std::size_t>(yy) * cw;
        for (int x = 0; x < cw; ++x) {
          lo_r[x] = std::min(lo_r[x], l[x]);
          hi_r[x] = std::max(hi_r[x], h[x]);
        }
      }
    }
  });
}

DisparityWindows sized(int width, int height, int min_disp, int max_disp) {
  DisparityWindows w;
  w.width = width;
  w.height = height;
  w.min_disp = min_disp;
  w.max_disp = max_disp;
  const std::size_t n = static_cast<std::size_t>(width) * height;
  w.lo.resize(n);
  w.units.resize(n);
  return w;
}

}  // namespace

DisparityWindows full_range_windows(int width, int height, int min_disp, int max_disp, Executor* executor) {
  SerialExecutor serial;
  Executor& ex = executor ? *executor : serial;
  DisparityWindows w = sized(width, height, min_disp, max_disp);
  const std::size_t n = w.lo.size();
  w.lo.assign(n, static_cast<std::int16_t>(min_disp));
  // whole 16-lane vectors: the coarsest level's 32 disparities (0..255 at
  // 1/8, matcher.cpp) take 32 lanes, 33 to 48 take 48, slot sweep widths
  w.units.assign(n, static_cast<std::uint8_t>(2 * ((windows_rows::units_for(max_disp - min_disp + 1) + 1) / 2)));
  finish_offsets(w, ex);
  return w;
}

DisparityWindows windows_from_coarse(const Disparity& coarse, int width, int height, int min_disp, int max_disp,
                                     const WindowParams& p, Executor* executor) {
  SerialExecutor serial;
  Executor& ex = executor ? *executor : serial;
  const int parts = ex.concurrency();
  DisparityWindows w = sized(width, height, min_disp, max_disp);
  const int cw = coarse.width(), ch = coarse.height();
  const int full_span = max_disp - min_disp + 1;
  const int cap = std::max(1, p.max_units) * kUnit;
  const int floor_w = std::clamp(p.min_units, 1, std::max(1, p.max_units)) * kUnit;

  const float inf = std::numeric_limits<float>::infinity();
  const std::size_t n_c = static_cast<std::size_t>(cw) * ch;
  // Bounds once per coarse pixel: the 4 fine pixels of a parent share them.
  UninitVector<float> lo_n, hi_n;
  neighbourhood_bounds(coarse, p.neighbourhood, ex, lo_n, hi_n);
  // Pixels without a valid neighbour look wider for something to centre
  // on. Where few do, that neighbourhood is scanned for each of them; where
  // many do (a wide unseen strip along the left border), the separable
  // filters give it to all at once. Both are exact: the same windows.
  const int rw = p.neighbourhood * 4 + 2;
  std::size_t lonely = 0;
  for (std::size_t i = 0; i < n_c; ++i) lonely += lo_n[i] == inf ? 1 : 0;
  UninitVector<float> lo_w, hi_w;
  if (lonely > n_c / 8) neighbourhood_bounds(coarse, rw, ex, lo_w, hi_w);
  // The wider bounds of a coarse row's lonely parents, when the filtered
  // ones were not worth computing: the (2 rw + 1)-row min and max of each
  // column the lonely parents' neighbourhoods touch (+inf never lowers the
  // min; for the max it counts as -inf), then each lonely parent's min and
  // max over its 2 rw + 1 columns. Min and max are exact in any order: the
  // same bounds as the filters. (Scanning each lonely parent's whole
  // neighbourhood took half of the full-resolution windows' time.)
  auto scan_wide = [&](int cy, const float* mn_row, std::vector<float>& col_mn, std::vector<float>& col_mx,
                       std::vector<float>& wmn, std::vector<float>& wmx) {
    int first = cw, last = -1;
    for (int cx = 0; cx < cw; ++cx)
      if (mn_row[cx] == inf) {
        first = std::min(first, cx);
        last = cx;
      }
    if (last < 0) return;
    const int a = std::max(0, first - rw), b = std::min(cw - 1, last + rw);
    std::fill(col_mn.begin() + a, col_mn.begin() + b + 1, inf);
    std::fill(col_mx.begin() + a, col_mx.begin() + b + 1, -inf);
    for (int yy = std::max(0, cy - rw); yy <= std::min(ch - 1, cy + rw); ++yy) {
      const float* row = coarse.row(yy);
      for (int x = a; x <= b; ++x) {
        col_mn[static_cast<std::size_t>(x)] = std::min(col_mn[static_cast<std::size_t>(x)], row[x]);
        col_mx[static_cast<std::size_t>(x)] = std::max(col_mx[static_cast<std::size_t>(x)], row[x] == inf ? -inf : row[x]);
      }
    }
    for (int cx = first; cx <= last; ++cx) {
      if (mn_row[cx] != inf) continue;
      float m = inf, M = -inf;
      for (int x = std::max(0, cx - rw); x <= std::min(cw - 1, cx + rw); ++x) {
        m = std::min(m, col_mn[static_cast<std::size_t>(x)]);
        M = std::max(M, col_mx[static_cast<std::size_t>(x)]);
      }
      wmn[static_cast<std::size_t>(cx)] = m;
      wmx[static_cast<std::size_t>(cx)] = M;
    }
  };

  // The window depends only on the coarse parent: decide it once per
  // parent, then give it to the (up to) four children.
  UninitVector<std::int16_t> lo_c(static_cast<std::size_t>(cw) * ch);  // every parent's, below
  UninitVector<std::uint8_t> ch_c(lo_c.size());
  const windows_rows::Rule rule{p.margin, min_disp, max_disp, full_span, cap, floor_w};
  parallel_ranges(ex, ch, parts, [&](int ya, int yb) {
    std::vector<float> wmn_row, wmx_row, col_mn, col_mx;  // scanned wider bounds, when not filtered
    if (lo_w.empty()) {
      wmn_row.assign(static_cast<std::size_t>(cw), inf);
      wmx_row.assign(static_cast<std::size_t>(cw), -inf);
      col_mn.resize(static_cast<std::size_t>(cw));
      col_mx.resize(static_cast<std::size_t>(cw));
    }
    for (int cy = ya; cy < yb; ++cy) {
      const std::size_t row = static_cast<std::size_t>(cy) * cw;
      const float* mn_row = lo_n.data() + row;
      const float *wmn = nullptr, *wmx = nullptr;
      if (!lo_w.empty()) {
        wmn = lo_w.data() + row;
        wmx = hi_w.data() + row;
      } else {
        scan_wide(cy, mn_row, col_mn, col_mx, wmn_row, wmx_row);
        wmn = wmn_row.data();
        wmx = wmx_row.data();
      }
      windows_rows::parent_windows(mn_row, hi_n.data() + row, coarse.row(cy), wmn, wmx, cw, rule, lo_c.data() + row,
                                   ch_c.data() + row);
    }
  });
  parallel_ranges(ex, height, parts, [&](int ya, int yb) {
  for (int y = ya; y < yb; ++y) {
    const std::size_t crow = static_cast<std::size_t>(std::min(y / 2, ch - 1)) * cw;
    const std::int16_t* lo_p = lo_c.data() + crow;
    const std::uint8_t* ch_p = ch_c.data() + crow;
    std::int16_t* lo_f = w.lo.data() + static_cast<std::size_t>(y) * width;
    std::uint8_t* ch_f = w.units.data() + static_cast<std::size_t>(y) * width;
    // two children per parent, then any odd last column from the last parent
    const int pairs = std::min(cw, width / 2);
    for (int cx = 0; cx < pairs; ++cx) {
      lo_f[2 * cx] = lo_f[2 * cx + 1] = lo_p[cx];
      ch_f[2 * cx] = ch_f[2 * cx + 1] = ch_p[cx];
    }
    for (int x = 2 * pairs; x < width; ++x) {
      lo_f[x] = lo_p[std::min(x / 2, cw - 1)];
      ch_f[x] = ch_p[std::min(x / 2, cw - 1)];
    }
  }
  });
  finish_offsets(w, ex);
  return w;
}

}  // namespace sw::core

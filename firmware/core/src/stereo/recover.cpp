#include "sw/core/stereo/recover.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "sw/core/stereo/census.hpp"

// The loops that count bits are cloned for x86-64 CPUs with POPCNT (every
// one since 2008; the baseline build would count them in software, three
// times slower); aarch64 counts with NEON's CNT in any case.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define SW_POPCOUNT_CLONES __attribute__((target_clones("popcnt", "default")))
#else
#define SW_POPCOUNT_CLONES
#endif

namespace sw::core {
namespace {

constexpr int kBits = 24;  // a 5x5 census code: the cost of a pixel that matches nothing

struct Views {
  const CensusImage& l;
  const CensusImage& r;
  int width, height;
};

// The census rows y - 1, y, y + 1 of both views (replicated at the top and
// bottom).
struct Rows3 {
  const std::uint32_t* l[3];
  const std::uint32_t* r[3];
};

Rows3 rows_around(const Views& v, int y) {
  Rows3 rw{};
  for (int k = 0; k < 3; ++k) {
    const int yy = std::clamp(y + k - 1, 0, v.height - 1);
    rw.l[k] = v.l.w[0].row(yy);
    rw.r[k] = v.r.w[0].row(yy);
  }
  return rw;
}

// The 3x3 census cost of left pixel x of the rows `rw` at disparity d
// (columns replicated at the borders; a neighbour whose match leaves the
// right image costs the full kBits). Interior pixels take nine straight
// loads.
[[gnu::always_inline]] inline int box_cost(const Views& v, const Rows3& rw, int x, int d) {
  int c = 0;
  if (x >= 1 && x + 1 < v.width && x - 1 - d >= 0) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t* l = rw.l[k] + x - 1;
      const std::uint32_t* r = rw.r[k] + x - 1 - d;
      c += __builtin_popcount(l[0] ^ r[0]) + __builtin_popcount(l[1] ^ r[1]) + __builtin_popcount(l[2] ^ r[2]);
    }
    return c;
  }
  for (int k = 0; k < 3; ++k)
    for (int dx = -1; dx <= 1; ++dx) {
      const int xx = std::clamp(x + dx, 0, v.width - 1), xr = xx - d;
      c += xr >= 0 ? __builtin_popcount(rw.l[k][xx] ^ rw.r[k][xr]) : kBits;
    }
  return c;
}

// The state of one pass, by tiles of p.tile pixels: each pixel's rounded
// disparity (-1: none) and its cost there; each tile's cost sum, its
// histogram of disparities (every other pixel of every other row: enough
// for its peaks), whether a pixel of it could be a suspect, its peaks.
struct Pass {
  const Views& v;
  const RecoverParams& p;
  int lo, hi, span, cols, rows;
  std::vector<std::int16_t> di, found;
  std::vector<std::uint16_t> cost, hist;
  std::vector<std::uint32_t> sum, area;
  std::vector<std::uint8_t> hot;
  std::vector<std::int16_t> peaks;

  Pass(const Views& views, const RecoverParams& params, int min_disp, int max_disp)
      : v(views), p(params), lo(min_disp), hi(max_disp), span(max_disp - min_disp + 1),
        cols((views.width + params.tile - 1) / params.tile), rows((views.height + params.tile - 1) / params.tile) {
    const std::size_t n = static_cast<std::size_t>(v.width) * v.height, tiles = static_cast<std::size_t>(cols) * rows;
    di.assign(n, -1);
    found.assign(n, -1);
    cost.assign(n, 0);
    hist.assign(tiles * static_cast<std::size_t>(span), 0);
    sum.assign(tiles, 0);
    area.assign(tiles, 0);
    hot.assign(tiles, 0);
    peaks.assign(tiles * static_cast<std::size_t>(p.peaks), -1);
  }
  [[nodiscard]] std::size_t tile_of(int x, int y) const {
    return static_cast<std::size_t>(y / p.tile) * cols + static_cast<std::size_t>(x / p.tile);
  }
  template <class F>
  void around(std::size_t k, F f) const {  // f(j) over tile k and its 8 neighbours
    const int tx = static_cast<int>(k % cols), ty = static_cast<int>(k / cols);
    for (int ny = std::max(0, ty - 1); ny <= std::min(rows - 1, ty + 1); ++ny)
      for (int nx = std::max(0, tx - 1); nx <= std::min(cols - 1, tx + 1); ++nx)
        f(static_cast<std::size_t>(ny) * cols + static_cast<std::size_t>(nx));
  }
};

// Pixel (x, y)'s disparity rounded to an integer of the range, -1 where
// it has none.
inline int rounded(const Pass& s, const Disparity& disp, int x, int y) {
  const float f = disp.at(x, y);
  const int r = std::isfinite(f) ? static_cast<int>(f + 0.5f) : -1;
  return r >= s.lo && r <= s.hi ? r : -1;
}

// The 3x3 cost at the pixel's own disparity; the full 9 kBits without one.
[[gnu::always_inline]] inline int own_cost(const Views& v, const Rows3& rw, int x, int d) {
  return d < 0 ? 9 * kBits : box_cost(v, rw, x, d);
}

// The rounded disparities, costs, cost sums, histograms and whether any
// cost passes the suspects' floor of tiles c0 .. c1 - 1 of a tile row, on
// the pixels of even column and row (a structure two pixels wide holds one in every other row; the
// suspects' neighbours are looked at when the search comes to them).
SW_POPCOUNT_CLONES void scan_tiles(Pass& s, const Disparity& disp, int row, int c0, int c1) {
  const int floor_cost = 9 * s.p.suspect_bits;
  const std::size_t first = static_cast<std::size_t>(row) * s.cols, span = static_cast<std::size_t>(s.span);
  for (std::size_t k = first + c0; k < first + c1; ++k) {
    std::fill_n(s.hist.data() + k * span, span, std::uint16_t{0});
    s.sum[k] = s.area[k] = 0;
    s.hot[k] = 0;
  }
  // row by row across the tiles (tile by tile, the strided reads of the
  // maps missed the caches: 41 % of the stage on one load)
  const int x0 = c0 * s.p.tile, x1 = std::min(s.v.width, c1 * s.p.tile);
  const int y0 = row * s.p.tile, y1 = std::min(s.v.height, y0 + s.p.tile);
  for (int y = y0; y < y1; y += 2) {
    const Rows3 rw = rows_around(s.v, y);
    for (int x = x0; x < x1; x += 2) {
      const std::size_t i = static_cast<std::size_t>(y) * s.v.width + x, k = first + static_cast<std::size_t>(x / s.p.tile);
      const int d = rounded(s, disp, x, y);
      s.di[i] = static_cast<std::int16_t>(d);
      const int c = own_cost(s.v, rw, x, d);
      s.cost[i] = static_cast<std::uint16_t>(c);
      s.sum[k] += static_cast<std::uint32_t>(c);
      ++s.area[k];
      s.hot[k] |= c > floor_cost ? 1 : 0;
      if (d >= 0) ++s.hist[k * span + static_cast<std::size_t>(d - s.lo)];
    }
  }
}

// The peaks of the histogram of tile k's 3x3 tiles (a bin and its two
// neighbours counted together), strongest first (the lower disparity of
// a tie), at least 2 reach + 1 apart so that their candidate runs do not
// overlap.
void find_peaks(Pass& s, std::size_t k, std::vector<std::uint32_t>& acc, std::vector<std::uint32_t>& smooth) {
  const std::size_t span = static_cast<std::size_t>(s.span);
  std::fill(acc.begin(), acc.end(), 0u);
  s.around(k, [&](std::size_t j) {
    const std::uint16_t* h = s.hist.data() + j * span;
    for (std::size_t d = 0; d < span; ++d) acc[d] += h[d];
  });
  for (std::size_t d = 0; d < span; ++d) smooth[d] = acc[d] + (d > 0 ? acc[d - 1] : 0) + (d + 1 < span ? acc[d + 1] : 0);
  std::int16_t* pk = s.peaks.data() + k * static_cast<std::size_t>(s.p.peaks);
  std::fill(pk, pk + s.p.peaks, std::int16_t{-1});
  for (int j = 0; j < s.p.peaks; ++j) {
    std::uint32_t best = 0;
    int at = -1;
    for (std::size_t d = 0; d < span; ++d)
      if (smooth[d] > best) {
        best = smooth[d];
        at = static_cast<int>(d);
      }
    if (at < 0) return;
    pk[j] = static_cast<std::int16_t>(at + s.lo);
    for (int d = std::max(0, at - 2 * s.p.reach); d <= std::min(s.span - 1, at + 2 * s.p.reach); ++d)
      smooth[static_cast<std::size_t>(d)] = 0;
  }
}

constexpr int kShortlist = 3;  // candidates whose 3x3 cost is computed, of the best single-pixel ones

// Of the candidate disparities of tile k (its peaks +- reach), the one
// whose 3x3 cost at left pixel x (right_view: at left pixel x + d, for
// right pixel x) is lowest, judged on the kShortlist best by the pixel's
// own cost; its 3x3 cost in *cost. -1 when there is none.
[[gnu::always_inline]] inline int best_candidate(const Pass& s, const Rows3& rw, std::size_t k, int x, bool right_view,
                                                 int* cost) {
  int sd[kShortlist], sc[kShortlist], m = 0;
  const std::int16_t* pk = s.peaks.data() + k * static_cast<std::size_t>(s.p.peaks);
  for (int j = 0; j < s.p.peaks && pk[j] >= 0; ++j)
    for (int d = std::max(s.lo, pk[j] - s.p.reach); d <= std::min(s.hi, pk[j] + s.p.reach); ++d) {
      const int xl = right_view ? x + d : x;
      if (xl - d < 0 || xl >= s.v.width) continue;
      const int c = __builtin_popcount(rw.l[1][xl] ^ rw.r[1][xl - d]);
      int at = m < kShortlist ? m++ : kShortlist;  // insert into the sorted shortlist
      while (at > 0 && sc[at - 1] > c) {
        if (at < kShortlist) {
          sc[at] = sc[at - 1];
          sd[at] = sd[at - 1];
        }
        --at;
      }
      if (at < kShortlist) {
        sc[at] = c;
        sd[at] = d;
      }
    }
  int best = -1, best_c = 1 << 30;
  for (int j = 0; j < m; ++j) {
    const int c = box_cost(s.v, rw, right_view ? x + sd[j] : x, sd[j]);
    if (c < best_c || (c == best_c && sd[j] < best)) {
      best_c = c;
      best = sd[j];
    }
  }
  *cost = best_c;
  return best;
}

// Tile k's suspects searched: found[i] is the disparity a suspect would
// take, -1 for the others.
SW_POPCOUNT_CLONES void search_row(Pass& s, const Disparity& disp, const std::vector<std::uint8_t>& wanted, int row) {
  const std::size_t first = static_cast<std::size_t>(row) * s.cols;
  std::vector<std::uint64_t> total(static_cast<std::size_t>(s.cols), 0), area(total.size(), 0);
  for (int c = 0; c < s.cols; ++c)
    s.around(first + static_cast<std::size_t>(c), [&](std::size_t j) {
      total[static_cast<std::size_t>(c)] += s.sum[j];
      area[static_cast<std::size_t>(c)] += s.area[j];
    });
  const int floor_cost = 9 * s.p.suspect_bits;
  const int y_begin = row * s.p.tile, y_end = std::min(s.v.height, y_begin + s.p.tile);
  for (int y0 = y_begin; y0 < y_end; y0 += 2) {
    const Rows3 rows[2] = {rows_around(s.v, y0), rows_around(s.v, std::min(y0 + 1, y_end - 1))};
    for (int x0 = 0; x0 < s.v.width; x0 += 2) {
      const std::size_t c = static_cast<std::size_t>(x0 / s.p.tile), k = first + c;
      if (!wanted[k]) continue;
      const int c0 = s.cost[static_cast<std::size_t>(y0) * s.v.width + x0];
      if (c0 <= floor_cost || 2 * static_cast<std::uint64_t>(c0) * area[c] <= 3 * total[c]) continue;  // not a suspect
      // the suspect and the three pixels of its 2x2 cell
      for (int y = y0; y < std::min(y_end, y0 + 2); ++y) {
        const Rows3& rw = rows[y - y0];
        for (int x = x0; x < std::min(s.v.width, x0 + 2); ++x) {
          const std::size_t i = static_cast<std::size_t>(y) * s.v.width + x;
          const bool sampled = x == x0 && y == y0;
          const int d_now = sampled ? s.di[i] : rounded(s, disp, x, y);
          const int c_now = sampled ? c0 : own_cost(s.v, rw, x, d_now);
          if (c_now <= floor_cost) continue;
          int cost = 0;
          const int d = best_candidate(s, rw, k, x, false, &cost);
          if (d < 0 || (d_now >= 0 && std::abs(d - d_now) <= 1)) continue;
          if (4 * cost >= 3 * c_now) continue;  // not clearly better
          int c_back = 0;
          const int back = best_candidate(s, rw, k, x - d, true, &c_back);
          if (back < 0 || std::abs(back - d) > 1) continue;  // the right view disagrees
          s.found[i] = static_cast<std::int16_t>(d);
        }
      }
    }
  }
}

// The found disparities of a tile row that enough neighbours share go into
// the map; `kept` counts them by tile.
void keep_row(const Pass& s, int row, Disparity& disp, std::vector<int>& kept) {
  const int W = s.v.width, H = s.v.height;
  const int y_begin = row * s.p.tile, y_end = std::min(H, y_begin + s.p.tile);
  for (int y = y_begin; y < y_end; ++y)
    for (int x = 0; x < W; ++x) {
      const int d = s.found[static_cast<std::size_t>(y) * W + x];
      if (d < 0) continue;
      int agree = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if ((dx == 0 && dy == 0) || xx < 0 || yy < 0 || xx >= W || yy >= H) continue;
          const int q = s.found[static_cast<std::size_t>(yy) * W + xx];
          agree += q >= 0 && std::abs(q - d) <= 1 ? 1 : 0;
        }
      if (agree < s.p.min_agreeing) continue;
      disp.at(x, y) = static_cast<float>(d);
      ++kept[static_cast<std::size_t>(row) * s.cols + static_cast<std::size_t>(x / s.p.tile)];
    }
}

// The tiles within one of a marked tile.
std::vector<std::uint8_t> grown(const Pass& s, const std::vector<std::uint8_t>& mark) {
  std::vector<std::uint8_t> out(mark.size(), 0);
  for (std::size_t k = 0; k < mark.size(); ++k)
    if (mark[k]) s.around(k, [&](std::size_t j) { out[j] = 1; });
  return out;
}

// Runs f(k) on the marked tiles, tile rows split over the executor.
template <class F>
void each_tile(Executor& ex, const Pass& s, const std::vector<std::uint8_t>& mark, F f) {
  parallel_ranges(ex, s.rows, ex.concurrency(), [&](int r0, int r1) {
    for (int r = r0; r < r1; ++r)
      for (int c = 0; c < s.cols; ++c) {
        const std::size_t k = static_cast<std::size_t>(r) * s.cols + static_cast<std::size_t>(c);
        if (mark[k]) f(k);
      }
  });
}

}  // namespace

// A pass scans the tiles whose disparities changed (all, the first time),
// finds the peaks and searches the suspects of the tiles within one of
// them (their surroundings and peaks changed), and keeps what agrees.
int recover_thin_structures(const Gray8& left, const Gray8& right, int min_disp, int max_disp, const RecoverParams& p,
                            Executor& ex, Disparity& disp) {
  if (!p.enabled || p.passes <= 0) return 0;
  CensusImage cl, cr;
  ex.run(2, [&](int k) { (k == 0 ? cl : cr) = census(k == 0 ? left : right, CensusWindow::k5x5); });
  const Views v{cl, cr, disp.width(), disp.height()};
  Pass s(v, p, min_disp, max_disp);
  std::vector<std::uint8_t> changed(static_cast<std::size_t>(s.cols) * s.rows, 1);
  int total = 0;
  for (int pass = 0; pass < p.passes; ++pass) {
    if (pass == 0)
      parallel_ranges(ex, s.rows, ex.concurrency(), [&](int r0, int r1) {
        for (int r = r0; r < r1; ++r) scan_tiles(s, disp, r, 0, s.cols);
      });
    else
      each_tile(ex, s, changed, [&](std::size_t k) {
        scan_tiles(s, disp, static_cast<int>(k / s.cols), static_cast<int>(k % s.cols), static_cast<int>(k % s.cols) + 1);
      });
    const std::vector<std::uint8_t> near = grown(s, changed);
    std::vector<std::uint8_t> wanted(near.size(), 0);
    for (std::size_t k = 0; k < near.size(); ++k) wanted[k] = near[k] & s.hot[k];
    each_tile(ex, s, near, [&](std::size_t k) { std::fill_n(s.peaks.data() + k * p.peaks, p.peaks, std::int16_t{-1}); });
    parallel_ranges(ex, s.rows, ex.concurrency(), [&](int r0, int r1) {
      std::vector<std::uint32_t> acc(static_cast<std::size_t>(s.span)), smooth(acc.size());
      for (int r = r0; r < r1; ++r)
        for (int c = 0; c < s.cols; ++c) {
          const std::size_t k = static_cast<std::size_t>(r) * s.cols + static_cast<std::size_t>(c);
          if (wanted[k]) find_peaks(s, k, acc, smooth);
        }
    });
    std::fill(s.found.begin(), s.found.end(), std::int16_t{-1});
    parallel_ranges(ex, s.rows, ex.concurrency(), [&](int r0, int r1) {
      for (int r = r0; r < r1; ++r) search_row(s, disp, wanted, r);
    });
    std::vector<int> kept(changed.size(), 0);
    parallel_ranges(ex, s.rows, ex.concurrency(), [&](int r0, int r1) {
      for (int r = r0; r < r1; ++r) keep_row(s, r, disp, kept);
    });
    int now = 0;
    for (std::size_t k = 0; k < kept.size(); ++k) {
      changed[k] = kept[k] > 0 ? 1 : 0;
      now += kept[k];
    }
    total += now;
    if (now == 0) break;
  }
  return total;
}

}  // namespace sw::core

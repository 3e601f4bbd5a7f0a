#include "sw/core/stereo/recover.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "sw/core/error.hpp"

// The loops that count bits are cloned for x86-64 CPUs with POPCNT (every
// one since 2008; the baseline build would count them in software, three
// times slower); aarch64 counts with NEON's CNT in any case. Flattened, so
// that what they call (the lambdas of each_find) is compiled into each
// clone: called out of line, it counted in software.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define SW_POPCOUNT_CLONES __attribute__((target_clones("popcnt", "default"), flatten))
#else
#define SW_POPCOUNT_CLONES __attribute__((flatten))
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

// The state of one pass, by tiles of p.tile pixels: each sample's (the
// pixels of even column and row) rounded disparity (-1: none) and its cost
// there; each tile's cost sum, its histogram of the samples' disparities
// (enough for its peaks), whether a sample of it could be a suspect, its
// peaks and whether they are computed; each pixel's forward find (-1:
// none), its agreeing neighbours and whether the right view agreed.
struct Pass {
  const Views& v;
  const RecoverParams& p;
  int lo, hi, span, cols, rows;
  int samples_per_row;
  std::unique_ptr<std::int16_t[]> di;   // written by the first scan before any read
  std::unique_ptr<std::uint16_t[]> cost;
  std::vector<std::int16_t>& fwd;        // the workspace's, -1 at rest
  std::vector<std::uint16_t> hist;
  std::vector<std::uint32_t> sum, area;
  std::vector<std::int16_t> bin_lo, bin_hi;  // by tile: the lowest and highest bin its histogram holds (lo > hi: none)
  std::vector<std::uint8_t> hot, peaked;
  std::vector<std::uint8_t>& agree;      // the workspace's, 0 at rest
  std::vector<std::uint8_t>& confirmed;  // the workspace's, 0 at rest
  std::vector<std::vector<std::uint32_t>> finds;  // by tile row: the pixels with a forward find, in order
  std::vector<std::int16_t> peaks;
  int max_cands;                       // peaks x (2 reach + 1)
  std::vector<std::int16_t> cands;     // by tile: its peaks' runs, clipped to the range
  std::vector<std::uint16_t> ncands;

  Pass(const Views& views, const RecoverParams& params, int min_disp, int max_disp, RecoverWorkspace& w)
      : v(views), p(params), lo(min_disp), hi(max_disp), span(max_disp - min_disp + 1),
        cols((views.width + params.tile - 1) / params.tile), rows((views.height + params.tile - 1) / params.tile),
        samples_per_row((views.width + 1) / 2), fwd(w.fwd), agree(w.agree), confirmed(w.confirmed) {
    const std::size_t n = static_cast<std::size_t>(v.width) * v.height, tiles = static_cast<std::size_t>(cols) * rows;
    const std::size_t samples = static_cast<std::size_t>(samples_per_row) * static_cast<std::size_t>((v.height + 1) / 2);
    di.reset(new std::int16_t[samples]);
    cost.reset(new std::uint16_t[samples]);
    if (fwd.size() != n) {
      fwd.assign(n, -1);
      agree.assign(n, 0);
      confirmed.assign(n, 0);
    }
    finds.resize(static_cast<std::size_t>(rows));
    hist.assign(tiles * static_cast<std::size_t>(span), 0);
    sum.assign(tiles, 0);
    bin_lo.assign(tiles, static_cast<std::int16_t>(span));
    bin_hi.assign(tiles, -1);
    area.assign(tiles, 0);
    hot.assign(tiles, 0);
    peaked.assign(tiles, 0);
    peaks.assign(tiles * static_cast<std::size_t>(p.peaks), -1);
    max_cands = p.peaks * (2 * p.reach + 1);
    cands.assign(tiles * static_cast<std::size_t>(max_cands), -1);
    ncands.assign(tiles, 0);
  }
  [[nodiscard]] std::size_t sample(int x, int y) const {  // x, y even
    return static_cast<std::size_t>(y / 2) * static_cast<std::size_t>(samples_per_row) + static_cast<std::size_t>(x / 2);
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

// A sample whose own pixel matches within kSureBits at its disparity is
// matched, whatever its neighbours do: its 3x3 cost is taken as nine times
// its own (under the suspects' floor, so never a suspect), and only the
// others are costed over 3x3.
constexpr int kSureBits = 2;

// The rounded disparities, costs, cost sums, histograms and whether any
// cost passes the suspects' floor of tiles c0 .. c1 - 1 of a tile row, on
// the pixels of even column and row (a structure two pixels wide holds one in every other row; the
// suspects' neighbours are looked at when the search comes to them).
SW_POPCOUNT_CLONES void scan_tiles(Pass& s, const Disparity& disp, int row, int c0, int c1) {
  const int floor_cost = 9 * s.p.suspect_bits, sure = std::min(kSureBits, s.p.suspect_bits - 1);
  const std::size_t first = static_cast<std::size_t>(row) * s.cols, span = static_cast<std::size_t>(s.span);
  for (std::size_t k = first + c0; k < first + c1; ++k) {
    if (s.bin_lo[k] <= s.bin_hi[k])
      std::fill(s.hist.data() + k * span + s.bin_lo[k], s.hist.data() + k * span + s.bin_hi[k] + 1, std::uint16_t{0});
    s.bin_lo[k] = static_cast<std::int16_t>(s.span);
    s.bin_hi[k] = -1;
    s.sum[k] = s.area[k] = 0;
    s.hot[k] = 0;
  }
  // row by row across the tiles (tile by tile, the strided reads of the
  // maps missed the caches: 41 % of the stage on one load)
  const int x0 = c0 * s.p.tile, x1 = std::min(s.v.width, c1 * s.p.tile);
  const int y0 = row * s.p.tile, y1 = std::min(s.v.height, y0 + s.p.tile);
  for (int y = y0; y < y1; y += 2) {
    const Rows3 rw = rows_around(s.v, y);
    std::int16_t* di = s.di.get() + s.sample(x0, y);
    std::uint16_t* cost = s.cost.get() + s.sample(x0, y);
    for (int c = c0; c < c1; ++c) {
      const std::size_t k = first + static_cast<std::size_t>(c);
      std::uint16_t* hist = s.hist.data() + k * span;
      std::uint32_t sum = 0, area = 0;
      int bin_lo = s.bin_lo[k], bin_hi = s.bin_hi[k];
      bool hot = false;
      for (int x = c * s.p.tile, xe = std::min(x1, (c + 1) * s.p.tile); x < xe; x += 2, ++di, ++cost) {
        const int d = rounded(s, disp, x, y);
        const int own = d >= 0 && x - d >= 0 ? __builtin_popcount(rw.l[1][x] ^ rw.r[1][x - d]) : kBits;
        const int cd = own <= sure ? 9 * own : own_cost(s.v, rw, x, d);
        *di = static_cast<std::int16_t>(d);
        *cost = static_cast<std::uint16_t>(cd);
        sum += static_cast<std::uint32_t>(cd);
        ++area;
        hot |= cd > floor_cost;
        if (d >= 0) {
          ++hist[d - s.lo];
          bin_lo = std::min(bin_lo, d - s.lo);
          bin_hi = std::max(bin_hi, d - s.lo);
        }
      }
      s.bin_lo[k] = static_cast<std::int16_t>(bin_lo);
      s.bin_hi[k] = static_cast<std::int16_t>(bin_hi);
      s.sum[k] += sum;
      s.area[k] += area;
      s.hot[k] |= hot ? 1 : 0;
    }
  }
}

// The peaks of the histogram of tile k's 3x3 tiles (a bin and its two
// neighbours counted together), strongest first (the lower disparity of
// a tie), at least 2 reach + 1 apart so that their candidate runs do not
// overlap.
void pick_peaks(Pass& s, std::size_t k) {
  const std::size_t span = static_cast<std::size_t>(s.span);
  std::int16_t* pk = s.peaks.data() + k * static_cast<std::size_t>(s.p.peaks);
  std::fill(pk, pk + s.p.peaks, std::int16_t{-1});
  s.peaked[k] = 1;
  int a = s.span, b = -1;  // the bins any of the 3x3 tiles holds
  s.around(k, [&](std::size_t j) {
    a = std::min<int>(a, s.bin_lo[j]);
    b = std::max<int>(b, s.bin_hi[j]);
  });
  if (b < a) return;
  // acc over bins a - 1 .. b + 1 (zero at both ends), smooth over the
  // bins within the range, the only ones that can be non-zero
  const int base = std::max(0, a - 1), top = std::min(s.span - 1, b + 1);
  std::vector<std::uint32_t> acc(static_cast<std::size_t>(b - a + 3), 0u), smooth(static_cast<std::size_t>(top - base + 1));
  s.around(k, [&](std::size_t j) {
    const std::uint16_t* h = s.hist.data() + j * span;
    for (int d = s.bin_lo[j]; d <= s.bin_hi[j]; ++d) acc[static_cast<std::size_t>(d - a + 1)] += h[d];
  });
  for (int d = base; d <= top; ++d) {
    const std::size_t i = static_cast<std::size_t>(d - a + 1);  // acc's index of bin d
    smooth[static_cast<std::size_t>(d - base)] = acc[i] + (i > 0 ? acc[i - 1] : 0) + (i + 1 < acc.size() ? acc[i + 1] : 0);
  }
  for (int j = 0; j < s.p.peaks; ++j) {
    std::uint32_t best = 0;
    int at = -1;
    for (int d = base; d <= top; ++d)
      if (smooth[static_cast<std::size_t>(d - base)] > best) {
        best = smooth[static_cast<std::size_t>(d - base)];
        at = d;
      }
    if (at < 0) return;
    pk[j] = static_cast<std::int16_t>(at + s.lo);
    for (int d = std::max(base, at - 2 * s.p.reach); d <= std::min(top, at + 2 * s.p.reach); ++d)
      smooth[static_cast<std::size_t>(d - base)] = 0;
  }
}

// Tile k's peaks and its candidates: each peak's run of +- reach, clipped
// to the range, strongest peak first.
void find_peaks(Pass& s, std::size_t k) {
  pick_peaks(s, k);
  const std::int16_t* pk = s.peaks.data() + k * static_cast<std::size_t>(s.p.peaks);
  std::int16_t* cand = s.cands.data() + k * static_cast<std::size_t>(s.max_cands);
  int n = 0;
  for (int j = 0; j < s.p.peaks && pk[j] >= 0; ++j)
    for (int d = std::max(s.lo, pk[j] - s.p.reach); d <= std::min(s.hi, pk[j] + s.p.reach); ++d)
      cand[n++] = static_cast<std::int16_t>(d);
  s.ncands[k] = static_cast<std::uint16_t>(n);
}

// Of the candidate disparities of tile k (its peaks +- reach), the one
// whose 3x3 cost at left pixel x (right_view: at left pixel x + d, for
// right pixel x) is lowest (the lower disparity of a tie), judged on the
// three best by the pixel's own cost (the earlier candidate of a
// tie); its 3x3 cost in *cost. -1 when there is none.
[[gnu::always_inline]] inline int best_candidate(const Pass& s, const Rows3& rw, std::size_t k, int x, bool right_view,
                                                 int* cost) {
  const std::int16_t* cand = s.cands.data() + k * static_cast<std::size_t>(s.max_cands);
  const auto n = static_cast<std::uint32_t>(s.ncands[k]), stride = static_cast<std::uint32_t>(s.max_cands);
  // keys: single-pixel cost, then the candidate's place; the three lowest kept, in order
  constexpr std::uint32_t kNone = ~0u;
  std::uint32_t k1 = kNone, k2 = kNone, k3 = kNone;
  for (std::uint32_t j = 0; j < n; ++j) {
    const int d = cand[j], xl = right_view ? x + d : x;
    if (xl - d < 0 || xl >= s.v.width) continue;
    const std::uint32_t key = static_cast<std::uint32_t>(__builtin_popcount(rw.l[1][xl] ^ rw.r[1][xl - d])) * stride + j;
    const std::uint32_t h1 = std::max(k1, key), h2 = std::max(k2, h1);
    k1 = std::min(k1, key);
    k2 = std::min(k2, h1);
    k3 = std::min(k3, h2);
  }
  int best = -1, best_c = 1 << 30;
  for (const std::uint32_t key : {k1, k2, k3}) {
    if (key == kNone) break;
    const int d = cand[key % stride];
    const int c = box_cost(s.v, rw, right_view ? x + d : x, d);
    if (c < best_c || (c == best_c && d < best)) {
      best_c = c;
      best = d;
    }
  }
  *cost = best_c;
  return best;
}

// The forward search of suspect (x0, y0) of tile k, whose 3x3 cost is c0,
// and of the three other pixels of its 2x2 cell (rows: the census rows
// around y0 and y0 + 1): fwd[i] is the disparity pixel i would take by
// the left view alone, listed in finds[row].
[[gnu::always_inline]] inline void search_cell(Pass& s, const Disparity& disp, const Rows3 (&rows)[2], std::size_t k,
                                               int x0, int y0, int y_end, int c0, int row) {
  const int floor_cost = 9 * s.p.suspect_bits;
  for (int y = y0; y < std::min(y_end, y0 + 2); ++y) {
    const Rows3& rw = rows[y - y0];
    for (int x = x0; x < std::min(s.v.width, x0 + 2); ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * s.v.width + x;
      const bool sampled = x == x0 && y == y0;
      const int d_now = sampled ? s.di[s.sample(x, y)] : rounded(s, disp, x, y);
      const int c_now = sampled ? c0 : own_cost(s.v, rw, x, d_now);
      if (c_now <= floor_cost) continue;
      int cost = 0;
      const int d = best_candidate(s, rw, k, x, false, &cost);
      if (d < 0 || (d_now >= 0 && std::abs(d - d_now) <= 1)) continue;
      if (4 * cost >= 3 * c_now) continue;  // not clearly better
      s.fwd[i] = static_cast<std::int16_t>(d);
      s.finds[static_cast<std::size_t>(row)].push_back(static_cast<std::uint32_t>(i));
    }
  }
}

// The suspects of the wanted tiles of tile row `row` searched: the samples
// whose 3x3 cost is above the floor and above 3/2 of the mean over their
// 3x3 tiles.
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
    for (std::size_t c = 0; c < static_cast<std::size_t>(s.cols); ++c) {
      const std::size_t k = first + c;
      if (!wanted[k]) continue;
      const int x_end = std::min(s.v.width, static_cast<int>(c + 1) * s.p.tile);
      for (int x0 = static_cast<int>(c) * s.p.tile; x0 < x_end; x0 += 2) {
        const int c0 = s.cost[s.sample(x0, y0)];
        if (c0 <= floor_cost || 2 * static_cast<std::uint64_t>(c0) * area[c] <= 3 * total[c]) continue;  // not a suspect
        if (!s.peaked[k]) find_peaks(s, k);
        search_cell(s, disp, rows, k, x0, y0, y_end, c0, row);
      }
    }
  }
}

// How many of pixel (x, y)'s 8 neighbours have a forward find within 1
// of d (confirmed: and the right view's agreement).
int agreeing(const Pass& s, int x, int y, int d, bool confirmed) {
  const int W = s.v.width, H = s.v.height;
  const auto agrees = [&](std::size_t j) {
    const int q = s.fwd[j];
    return q >= 0 && std::abs(q - d) <= 1 && (!confirmed || s.confirmed[j]) ? 1 : 0;
  };
  const std::size_t i = static_cast<std::size_t>(y) * W + x;
  if (x >= 1 && y >= 1 && x + 1 < W && y + 1 < H)  // interior: the eight straight
    return agrees(i - W - 1) + agrees(i - W) + agrees(i - W + 1) + agrees(i - 1) + agrees(i + 1) + agrees(i + W - 1) +
           agrees(i + W) + agrees(i + W + 1);
  int n = 0;
  for (int yy = std::max(0, y - 1); yy <= std::min(H - 1, y + 1); ++yy)
    for (int xx = std::max(0, x - 1); xx <= std::min(W - 1, x + 1); ++xx)
      n += xx != x || yy != y ? agrees(static_cast<std::size_t>(yy) * W + xx) : 0;
  return n;
}

// Calls f(x, y, i) on the forward finds of tile row `row`.
template <class F>
void each_find(const Pass& s, int row, F f) {
  for (const std::uint32_t i : s.finds[static_cast<std::size_t>(row)])
    f(static_cast<int>(i % static_cast<std::uint32_t>(s.v.width)), static_cast<int>(i / static_cast<std::uint32_t>(s.v.width)),
      static_cast<std::size_t>(i));
}

// How many agreeing neighbours each forward find of a tile row has.
void count_agreeing(Pass& s, int row) {
  each_find(s, row, [&](int x, int y, std::size_t i) { s.agree[i] = static_cast<std::uint8_t>(agreeing(s, x, y, s.fwd[i], false)); });
}

// The right view's check of the forward finds that could be kept or help
// keep one: a pixel is kept only with min_agreeing agreeing neighbours,
// so only such a pixel and its agreeing neighbours need the check.
// The finds left unchecked cannot change what keep_row keeps.
SW_POPCOUNT_CLONES void confirm_row(Pass& s, int row) {
  const int W = s.v.width, H = s.v.height, m = s.p.min_agreeing;
  int row_y = -1;
  Rows3 rw{};
  each_find(s, row, [&](int x, int y, std::size_t i) {
    const int d = s.fwd[i];
    bool matters = s.agree[i] >= m;
    for (int yy = std::max(0, y - 1); yy <= std::min(H - 1, y + 1) && !matters; ++yy)
      for (int xx = std::max(0, x - 1); xx <= std::min(W - 1, x + 1) && !matters; ++xx) {
        const std::size_t j = static_cast<std::size_t>(yy) * W + xx;
        matters = s.fwd[j] >= 0 && std::abs(s.fwd[j] - d) <= 1 && s.agree[j] >= m;
      }
    if (!matters) return;
    if (y != row_y) rw = rows_around(s.v, row_y = y);
    int c_back = 0;
    const int back = best_candidate(s, rw, s.tile_of(x, y), x - d, true, &c_back);
    s.confirmed[i] = back >= 0 && std::abs(back - d) <= 1 ? 1 : 0;  // the right view agrees
  });
}

// The confirmed finds of a tile row that enough confirmed neighbours share
// go into the map; `kept` counts them by tile.
void keep_row(const Pass& s, int row, Disparity& disp, std::vector<int>& kept) {
  each_find(s, row, [&](int x, int y, std::size_t i) {
    const int d = s.fwd[i];
    if (!s.confirmed[i] || agreeing(s, x, y, d, true) < s.p.min_agreeing) return;
    disp.at(x, y) = static_cast<float>(d);
    ++kept[s.tile_of(x, y)];
  });
}

// The finds of a tile row cleared for the next pass.
void clear_finds(Pass& s, int row) {
  for (const std::uint32_t i : s.finds[static_cast<std::size_t>(row)]) {
    s.fwd[i] = -1;
    s.agree[i] = s.confirmed[i] = 0;
  }
  s.finds[static_cast<std::size_t>(row)].clear();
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

// Runs f(row) on every tile row, split over the executor.
template <class F>
void each_row(Executor& ex, const Pass& s, F f) {
  parallel_ranges(ex, s.rows, ex.concurrency(), [&](int r0, int r1) {
    for (int r = r0; r < r1; ++r) f(r);
  });
}


// Tile k's peaks against an earlier copy.
bool peaks_moved(const Pass& s, std::size_t k, const std::vector<std::int16_t>& old_peaks) {
  const std::size_t n = static_cast<std::size_t>(s.p.peaks);
  return !std::equal(s.peaks.begin() + k * n, s.peaks.begin() + (k + 1) * n, old_peaks.begin() + k * n);
}

}  // namespace

// A pass scans the tiles whose disparities changed (all, the first time)
// and finds the peaks of the tiles within one of them. The first pass
// searches every hot tile; a later one only the tiles within one of a tile
// whose peaks moved: elsewhere the candidates are those already tried, and
// the pixels kept have left the suspects. Forward finds, then the agreement
// among them, then the right view's check where it can decide, then what
// agrees is kept.
int recover_thin_structures(const CensusImage& left, const CensusImage& right, int min_disp, int max_disp,
                            const RecoverParams& p, Executor& ex, Disparity& disp, RecoverWorkspace* workspace) {
  if (!p.enabled || p.passes <= 0) return 0;
  if (left.words != 1 || right.words != 1)
    throw Error(ErrorCode::kInvalidArgument, "the thin-structure recovery needs the 5x5 census");
  const Views v{left, right, disp.width(), disp.height()};
  RecoverWorkspace local;
  Pass s(v, p, min_disp, max_disp, workspace ? *workspace : local);
  const std::size_t tiles = static_cast<std::size_t>(s.cols) * s.rows;
  std::vector<std::uint8_t> changed(tiles, 1), moved(tiles, 1), old_hot(tiles, 0);
  std::vector<std::int16_t> old_peaks(s.peaks.size(), -1);
  int total = 0;
  for (int pass = 0; pass < p.passes; ++pass) {
    if (pass == 0)  // row by row across the tiles
      each_row(ex, s, [&](int r) { scan_tiles(s, disp, r, 0, s.cols); });
    else
      each_tile(ex, s, changed, [&](std::size_t k) {
        const int c = static_cast<int>(k % s.cols);
        scan_tiles(s, disp, static_cast<int>(k / s.cols), c, c + 1);
      });
    const std::vector<std::uint8_t> near = grown(s, changed);
    if (pass > 0)  // the first pass finds the peaks of the tiles that have a suspect when it meets one
      each_tile(ex, s, near, [&](std::size_t k) {
        const bool had = s.peaked[k] != 0;  // had a suspect
        std::fill_n(s.peaks.data() + k * p.peaks, p.peaks, std::int16_t{-1});
        s.ncands[k] = 0;
        s.peaked[k] = 0;
        if (had && s.hot[k]) find_peaks(s, k);
        moved[k] = (had && peaks_moved(s, k, old_peaks)) || (s.hot[k] && !old_hot[k]) ? 1 : 0;
      });
    if (pass > 0)
      for (std::size_t k = 0; k < tiles; ++k) moved[k] &= near[k];
    std::vector<std::uint8_t> wanted = grown(s, moved);
    for (std::size_t k = 0; k < tiles; ++k) wanted[k] &= s.hot[k];
    each_row(ex, s, [&](int r) { search_row(s, disp, wanted, r); });
    each_row(ex, s, [&](int r) { count_agreeing(s, r); });
    each_row(ex, s, [&](int r) { confirm_row(s, r); });
    std::vector<int> kept(tiles, 0);
    each_row(ex, s, [&](int r) { keep_row(s, r, disp, kept); });
    each_row(ex, s, [&](int r) { clear_finds(s, r); });
    int now = 0;
    for (std::size_t k = 0; k < tiles; ++k) {
      changed[k] = kept[k] > 0 ? 1 : 0;
      now += kept[k];
    }
    total += now;
    if (now == 0) break;
    old_peaks = s.peaks;
    old_hot = s.hot;
  }
  return total;
}

}  // namespace sw::core

// Scalar twins of the SIMD kernels: the definitions the kernels must meet.
#include <algorithm>

#include "kernels.hpp"
#include "stereo/decide.hpp"

namespace sw::core::kern {
namespace {
std::uint16_t sat_add(std::uint16_t a, std::uint16_t b) {
  const unsigned s = unsigned{a} + unsigned{b};
  return static_cast<std::uint16_t>(s > 0xFFFF ? 0xFFFF : s);
}
}  // namespace

void cost_window_scalar(const std::uint32_t* rrev0, const std::uint32_t* rrev1, std::uint32_t left0,
                        std::uint32_t left1, int words, int w, int valid_begin, int valid_end, std::uint16_t* cost) {
  // A window with no candidate at all costs +inf: its path values are +inf
  // with a minimum of +inf, which a successor's step turns into a path
  // start (L = C), as it does in 8 bits.
  const std::uint16_t outside = valid_begin < valid_end ? kCostOutside : kInf;
  for (int k = 0; k < w; ++k) {
    int c = __builtin_popcount(left0 ^ rrev0[k]);
    if (words == 2) c += __builtin_popcount(left1 ^ rrev1[k]);
    cost[k] = (k < valid_begin || k >= valid_end) ? outside : static_cast<std::uint16_t>(c);
  }
}

std::uint16_t path_step_scalar(const std::uint16_t* cost, const std::uint16_t* prev, std::uint16_t minq,
                               std::uint16_t p1, std::uint16_t p2, int w, std::uint16_t* out, std::uint16_t* sum,
                               bool accumulate) {
  const std::uint16_t jump = sat_add(minq, p2);
  std::uint16_t m = kInf;
  for (int k = 0; k < w; ++k) {
    std::uint16_t t = std::min({prev[k], sat_add(prev[k - 1], p1), sat_add(prev[k + 1], p1), jump});
    const std::uint16_t l = sat_add(cost[k], static_cast<std::uint16_t>(t - minq));
    out[k] = l;
    sum[k] = accumulate ? sat_add(sum[k], l) : l;
    m = std::min(m, l);
  }
  return m;
}

std::uint16_t path_start_scalar(const std::uint16_t* cost, int w, std::uint16_t* out, std::uint16_t* sum,
                                bool accumulate) {
  std::uint16_t m = kInf;
  for (int k = 0; k < w; ++k) {
    out[k] = cost[k];
    sum[k] = accumulate ? sat_add(sum[k], cost[k]) : cost[k];
    m = std::min(m, cost[k]);
  }
  return m;
}

void pixel_paths_scalar(int paths, const std::uint16_t* cost, const std::uint16_t* const* prev,
                        const std::uint16_t* minq, const std::uint16_t* p2, std::uint16_t p1, int w,
                        std::uint16_t* const* out, std::uint16_t* mins, std::uint16_t* sum) {
  for (int j = 0; j < paths; ++j) mins[j] = path_step_scalar(cost, prev[j], minq[j], p1, p2[j], w, out[j], sum, j != 0);
}

Winner select_winner_scalar(const std::uint16_t* s, int w, int begin, int end) {
  (void)w;
  Winner r{kInf, -1, kInf};
  for (int k = begin; k < end; ++k) {
    if (s[k] < r.best) {
      r.best = s[k];
      r.index = k;
    }
  }
  for (int k = begin; k < end; ++k) {
    if (k >= r.index - 1 && k <= r.index + 1) continue;
    r.second = std::min(r.second, s[k]);
  }
  return r;
}

void select_group8_scalar(const std::uint16_t* s, const std::int16_t* lo, SubpixelFit fit, unsigned uniq, int* d,
                          float* v) {
  for (int i = 0; i < 8; ++i) {
    const std::uint16_t* si = s + kUnit * i;
    const Decision r = decide(select_winner_scalar(si, kUnit, 0, kUnit), si, lo[i], 0, kUnit, fit, uniq);
    d[i] = r.d;
    v[i] = r.v;
  }
}

void right_min_scalar(const std::uint16_t* s, int w, int begin, int end, int lo, std::uint16_t* best,
                      std::uint16_t* disp) {
  (void)w;
  for (int k = begin; k < end; ++k) {
    if (s[k] < best[k]) {
      best[k] = s[k];
      disp[k] = static_cast<std::uint16_t>(lo + k);
    }
  }
}

void byte_pixel_scalar(int g, const std::uint8_t* pred, const int* shift, const std::uint8_t* p2, std::uint8_t p1,
                         const std::uint8_t* cost, std::uint8_t* out, std::uint16_t* sum) {
  auto sat = [](int v) { return static_cast<std::uint8_t>(v > 255 ? 255 : v); };
  for (int k = 0; k < g; ++k) sum[k] = 0;
  for (int j = 0; j < 4; ++j) {
    const std::uint8_t* q = pred + j * g;
    std::uint8_t m = 255;
    for (int i = 0; i < g; ++i) m = std::min(m, q[i]);
    auto at = [&](long i) -> int { return i >= 0 && i < g ? q[i] : 255; };
    const long s = shift[j];
    for (int k = 0; k < g; ++k) {
      const int best = std::min({at(k + s), int{sat(at(k + s - 1) + p1)}, int{sat(at(k + s + 1) + p1)}, int{sat(m + p2[j])}});
      out[j * g + k] = sat(cost[k] + best - m);
      sum[k] = static_cast<std::uint16_t>(sum[k] + out[j * g + k]);
    }
  }
}

void p2_table(int p1, int p2, bool adaptive, int gradient, std::uint16_t* out) {
  for (int g = -255; g <= 255; ++g) {
    const long long a = g < 0 ? -g : g;
    const long long v = adaptive ? static_cast<long long>(p2) * gradient / (gradient + a) : p2;
    out[g + 255] = static_cast<std::uint16_t>(std::max<long long>(p1 + 1, v));
  }
}

P2Formula p2_formula(int p1, int p2, bool adaptive, int gradient, const std::uint16_t* p2_by_step) {
  P2Formula f;
  f.num = adaptive ? static_cast<float>(p2) * static_cast<float>(gradient) : static_cast<float>(p2);
  f.den = adaptive ? static_cast<float>(gradient) : 1.0f;
  f.slope = adaptive ? 1.0f : 0.0f;
  f.least = p1 + 1;
  f.exact = true;
  for (int g = -255; g <= 255 && f.exact; ++g) f.exact = f.at(g < 0 ? -g : g) == p2_by_step[g];
  return f;
}

void step_inputs_pixel(const StepRow& r, const std::uint16_t* p2_by_step, int x, std::uint32_t* shifts,
                       std::uint32_t* p2s) {
  int shift[4];
  std::uint32_t p2 = 0;
  for (int j = 0; j < 4; ++j) {
    const bool row_above = j < 3;
    const int q = std::clamp(row_above ? x - 1 + j : x - r.dir, 0, r.width - 1);
    shift[j] = r.lo[x] - (row_above ? r.lo_prev[q] : r.lo[q]);
    const int g = int{r.img[x]} - int{row_above ? r.img_prev[q] : r.img[q]};
    p2 |= static_cast<std::uint32_t>(p2_by_step[g]) << (8 * j);
  }
  shifts[x] = pack_shifts(shift);
  p2s[x] = p2;
}

void step_inputs_scalar(const StepRow& r, const std::uint16_t* p2_by_step, std::uint32_t* shifts, std::uint32_t* p2s) {
  for (int x = 0; x < r.width; ++x) step_inputs_pixel(r, p2_by_step, x, shifts, p2s);
}

}  // namespace sw::core::kern

// Every SIMD kernel of the matcher against its scalar twin, bit for bit, on
// random inputs, for every target this CPU can run (x86-64: AVX2, AVX3_DL
// and the scalar baseline; aarch64 under qemu: NEON and the baseline).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <vector>

#include "../../firmware/core/src/stereo/kernels.hpp"
#include "each_target.hpp"

namespace sw::core::kern {
namespace {

struct Rng {
  std::mt19937 g{12345};
  int uniform(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(g); }
};

using test::for_each_target;

TEST(Kernels, CostWindowMatchesScalar) {
  Rng r;
  for (int trial = 0; trial < 300; ++trial) {
    const int w = kUnit * r.uniform(1, 8);
    const int words = r.uniform(1, 2);
    std::vector<std::uint32_t> a(w + 64), b(w + 64);
    for (auto& v : a) v = static_cast<std::uint32_t>(r.g()) & 0x7FFFFFFFu;
    for (auto& v : b) v = static_cast<std::uint32_t>(r.g()) & 0x7FFFFFFFu;
    const auto l0 = static_cast<std::uint32_t>(r.g()) & 0x7FFFFFFFu, l1 = static_cast<std::uint32_t>(r.g()) & 0x7FFFFFFFu;
    // every tenth window without a candidate: all +inf (see kernels.hpp)
    const int vb = r.uniform(-3, w / 2), ve = trial % 10 == 0 ? std::max(vb, 0) : r.uniform(w / 2, w + 3);
    std::vector<std::uint16_t> ref(w + 32, 7), got(w + 32, 7);
    cost_window_scalar(a.data(), b.data(), l0, l1, words, w, vb, ve, ref.data());
    for_each_target([&] {
      std::fill(got.begin(), got.end(), 7);
      cost_window(a.data(), b.data(), l0, l1, words, w, vb, ve, got.data());
      for (int k = 0; k < w; ++k) ASSERT_EQ(got[k], ref[k]) << "lane " << k;
      for (int k = w; k < w + 32; ++k) ASSERT_EQ(got[k], 7) << "wrote past the window";
    });
  }
}

// The slot sweep's kernels for a window with every lane a candidate (16 or
// 8 lanes), held against the scalar twin of the general one for that case.
TEST(Kernels, CostFullMatchesScalar) {
  Rng r;
  for (int trial = 0; trial < 300; ++trial) {
    const int words = r.uniform(1, 2);
    const int w = trial % 2 ? kChunk : kUnit;
    std::vector<std::uint32_t> a(kChunk + 64), b(kChunk + 64);
    for (auto& v : a) v = static_cast<std::uint32_t>(r.g()) & 0x7FFFFFFFu;
    for (auto& v : b) v = static_cast<std::uint32_t>(r.g()) & 0x7FFFFFFFu;
    const auto l0 = static_cast<std::uint32_t>(r.g()) & 0x7FFFFFFFu, l1 = static_cast<std::uint32_t>(r.g()) & 0x7FFFFFFFu;
    std::vector<std::uint16_t> ref(kChunk + 32, 7), got(kChunk + 32, 7);
    cost_window_scalar(a.data(), b.data(), l0, l1, words, w, 0, w, ref.data());
    for_each_target([&] {
      std::fill(got.begin(), got.end(), 7);
      (w == kChunk ? cost_full16 : cost_full8)(a.data(), b.data(), l0, l1, words, got.data());
      for (int k = 0; k < w; ++k) ASSERT_EQ(got[k], ref[k]) << "lane " << k << " words " << words << " w " << w;
      for (int k = w; k < kChunk + 32; ++k) ASSERT_EQ(got[k], 7) << "wrote past the window";
    });
  }
}

TEST(Kernels, SelectWinnerMatchesScalar) {
  Rng r;
  for (int trial = 0; trial < 500; ++trial) {
    const int w = kUnit * r.uniform(1, 8);
    std::vector<std::uint16_t> s(w);
    // few distinct values: many ties, so "first index of the minimum" matters
    const int spread = trial % 2 ? 10 : 60000;
    for (auto& v : s) v = static_cast<std::uint16_t>(r.uniform(0, spread));
    const int begin = r.uniform(0, w / 2), end = r.uniform(begin, w);
    const Winner ref = select_winner_scalar(s.data(), w, begin, end);
    for_each_target([&] {
      const Winner got = select_winner(s.data(), w, begin, end);
      ASSERT_EQ(got.best, ref.best);
      ASSERT_EQ(got.index, ref.index);
      ASSERT_EQ(got.second, ref.second);
    });
  }
}

// The twin itself on a case worked by hand: a flat predecessor with one
// minimum; the recurrence must pull the neighbours to minq + P1.
TEST(Kernels, PathStepScalarByHand) {
  const int w = kChunk, pad = kEntryPad;
  std::vector<std::uint16_t> prev(w + 2 * kEntryPad, kInf);
  for (int k = 0; k < w; ++k) prev[pad + k] = 100;
  prev[pad + 5] = 40;
  std::vector<std::uint16_t> cost(w, 3), out(w), sum(w, 0);
  const auto m = path_step_scalar(cost.data(), prev.data() + pad, 40, 10, 30, w, out.data(), sum.data(), true);
  EXPECT_EQ(out[5], 3);            // 3 + 40 - 40
  EXPECT_EQ(out[4], 3 + 10);       // neighbour: minq + P1
  EXPECT_EQ(out[6], 3 + 10);
  EXPECT_EQ(out[0], 3 + 30);       // far: minq + P2 (< 100)
  EXPECT_EQ(m, 3);
  EXPECT_EQ(sum[4], 13);
}

}  // namespace
}  // namespace sw::core::kern

namespace sw::core::kern {
namespace {
TEST(Kernels, RightMinMatchesScalar) {
  Rng r;
  for (int trial = 0; trial < 500; ++trial) {
    const int w = kUnit * r.uniform(1, 8);
    std::vector<std::uint16_t> s(w), best0(w + 16), disp0(w + 16);
    const int spread = trial % 2 ? 12 : 60000;
    for (auto& v : s) v = static_cast<std::uint16_t>(r.uniform(0, spread));
    for (auto& v : best0) v = static_cast<std::uint16_t>(r.uniform(0, spread));
    for (auto& v : disp0) v = static_cast<std::uint16_t>(r.uniform(0, 4000));
    const int begin = r.uniform(0, w / 2), end = r.uniform(begin, w), lo = r.uniform(0, 3000);
    auto best_ref = best0, disp_ref = disp0;
    right_min_scalar(s.data(), w, begin, end, lo, best_ref.data(), disp_ref.data());
    for_each_target([&] {
      auto best = best0, disp = disp0;
      right_min(s.data(), w, begin, end, lo, best.data(), disp.data());
      ASSERT_EQ(best, best_ref);
      ASSERT_EQ(disp, disp_ref);
    });
  }
}

// The fused kernel of a whole window (16 or 8 lanes) against the two
// scalar twins in order.
TEST(Kernels, SelectFullMatchesRightMinThenSelectWinner) {
  Rng r;
  for (int trial = 0; trial < 1000; ++trial) {
    const int w = trial % 2 ? kChunk : kUnit;
    std::vector<std::uint16_t> s(w), best0(w + 8), disp0(w + 8);
    const int spread = trial % 4 < 2 ? 12 : 60000;
    for (auto& v : s) v = static_cast<std::uint16_t>(r.uniform(0, spread));
    for (auto& v : best0) v = static_cast<std::uint16_t>(r.uniform(0, spread));
    for (auto& v : disp0) v = static_cast<std::uint16_t>(r.uniform(0, 4000));
    const int lo = r.uniform(0, 3000);
    auto best_ref = best0, disp_ref = disp0;
    right_min_scalar(s.data(), w, 0, w, lo, best_ref.data(), disp_ref.data());
    const Winner ref = select_winner_scalar(s.data(), w, 0, w);
    for_each_target([&] {
      auto best = best0, disp = disp0;
      const Winner got = (w == kChunk ? select_full16 : select_full8)(s.data(), lo, best.data(), disp.data());
      ASSERT_EQ(got.best, ref.best);
      ASSERT_EQ(got.index, ref.index);
      ASSERT_EQ(got.second, ref.second);
      ASSERT_EQ(best, best_ref);  // including the lanes past the window, untouched
      ASSERT_EQ(disp, disp_ref);
    });
  }
}
}  // namespace
}  // namespace sw::core::kern

namespace sw::core::kern {
namespace {
TEST(Kernels, PixelPathsMatchesScalarIncludingPathStarts) {
  Rng r;
  const int pad = 64 + kChunk;
  std::vector<std::uint16_t> all_inf(3 * 64 + 2 * kChunk, kInf);
  for (int trial = 0; trial < 400; ++trial) {
    const int paths = trial % 2 ? 4 : 2;
    const int w = kUnit * r.uniform(1, 8);
    std::vector<std::vector<std::uint16_t>> preds(4, std::vector<std::uint16_t>(3 * 64 + 2 * kChunk + 64, kInf));
    const std::uint16_t* prev[4];
    std::uint16_t minq[4], p2[4];
    for (int j = 0; j < paths; ++j) {
      if (r.uniform(0, 4) == 0) {  // a path start
        prev[j] = all_inf.data() + pad;
        minq[j] = 0;
        p2[j] = 0;
        continue;
      }
      const int wq = kUnit * r.uniform(1, 8);
      minq[j] = kInf;
      for (int k = 0; k < wq; ++k) {
        preds[j][pad + k] = static_cast<std::uint16_t>(r.uniform(0, 3000));
        minq[j] = std::min(minq[j], preds[j][pad + k]);
      }
      prev[j] = preds[j].data() + pad + r.uniform(-(w + 1), wq + 1);
      p2[j] = static_cast<std::uint16_t>(r.uniform(20, 4000));
    }
    std::vector<std::uint16_t> cost(w);
    for (auto& c : cost) c = static_cast<std::uint16_t>(r.uniform(0, 10) == 0 ? kCostOutside : r.uniform(0, 62));
    const auto p1 = static_cast<std::uint16_t>(r.uniform(1, 19));
    std::vector<std::vector<std::uint16_t>> out_ref(4, std::vector<std::uint16_t>(w)), out(4, std::vector<std::uint16_t>(w));
    std::uint16_t* o_ref[4] = {out_ref[0].data(), out_ref[1].data(), out_ref[2].data(), out_ref[3].data()};
    std::uint16_t* o[4] = {out[0].data(), out[1].data(), out[2].data(), out[3].data()};
    std::vector<std::uint16_t> sum_ref(w), sum(w);
    std::uint16_t mins_ref[4], mins[4];
    pixel_paths_scalar(paths, cost.data(), prev, minq, p2, p1, w, o_ref, mins_ref, sum_ref.data());
    // a start must give L = C exactly
    for (int j = 0; j < paths; ++j) {
      if (prev[j] == all_inf.data() + pad) {
        ASSERT_EQ(out_ref[j], cost);
      }
    }
    for_each_target([&] {
      pixel_paths(paths, cost.data(), prev, minq, p2, p1, w, o, mins, sum.data());
      ASSERT_EQ(sum, sum_ref);
      for (int j = 0; j < paths; ++j) {
        ASSERT_EQ(out[j], out_ref[j]);
        ASSERT_EQ(mins[j], mins_ref[j]);
      }
    });
  }
}
}  // namespace
}  // namespace sw::core::kern

namespace sw::core::kern {
namespace {
// The 8-bit step against its twin on any bytes: +inf (255) everywhere and
// nowhere, shifts within and far beyond the groups, saturating penalties.
TEST(Kernels, BytePixelMatchesScalar) {
  Rng r;
  for (int trial = 0; trial < 600; ++trial) {
    const int g = trial % 2 ? 16 : 8;
    std::vector<std::uint8_t> pred(4 * g), cost(g), out_ref(4 * g), out(4 * g);
    const int inf_share = r.uniform(0, 4);  // in 4ths of the lanes
    for (auto& v : pred) v = static_cast<std::uint8_t>(r.uniform(0, 3) < inf_share ? 255 : r.uniform(0, 254));
    for (auto& v : cost) v = static_cast<std::uint8_t>(r.uniform(0, 7) == 0 ? 255 : r.uniform(0, 62));
    int shift[4];
    std::uint8_t p2[4];
    for (int j = 0; j < 4; ++j) {
      shift[j] = r.uniform(0, 9) == 0 ? r.uniform(-300, 300) : r.uniform(-(g + 3), g + 3);
      p2[j] = static_cast<std::uint8_t>(r.uniform(1, 255));
    }
    const auto p1 = static_cast<std::uint8_t>(r.uniform(1, 120));
    std::vector<std::uint16_t> sum_ref(g), sum(g);
    byte_pixel_scalar(g, pred.data(), shift, p2, p1, cost.data(), out_ref.data(), sum_ref.data());
    for_each_target([&] {
      std::fill(out.begin(), out.end(), 0);
      byte_pixel(g, pred.data(), shift, p2, p1, cost.data(), out.data(), sum.data());
      ASSERT_EQ(out, out_ref) << "g " << g;
      ASSERT_EQ(sum, sum_ref) << "g " << g;
    });
  }
}

// Right views kept in banks and merged against one array updated by every
// pixel in order: rows of pixels with 8- and 16-lane windows at random
// starts, sums from a narrow range (many ties between pixels) and +inf.
TEST(Kernels, MergedBanksAreOneArrayInPixelOrder) {
  Rng r;
  for (int trial = 0; trial < 200; ++trial) {
    const int W = r.uniform(1, 300), w = trial % 2 ? 16 : 8, banks = 4;
    const std::size_t len = static_cast<std::size_t>(W + w + kChunk);
    std::vector<std::uint16_t> best1(len, kInf), disp1(len, kInf), best(banks * len, kInf), disp(banks * len, kInf);
    const int range = trial % 3 == 0 ? 3 : 400;
    std::vector<std::uint16_t> s(w);
    for (int x = 0; x < W; ++x) {
      const int lo = r.uniform(0, std::max(0, x));
      for (auto& v : s) v = static_cast<std::uint16_t>(r.uniform(0, 9) == 0 ? kInf : r.uniform(0, range));
      const int b = r.uniform(0, 2), e = std::min(w, x - lo + 1);
      const std::size_t j0 = static_cast<std::size_t>(W - 1 - x + lo);
      right_min_scalar(s.data(), w, b, e, lo, best1.data() + j0, disp1.data() + j0);
      const std::size_t bank = static_cast<std::size_t>(x % banks) * len;
      right_min_scalar(s.data(), w, b, e, lo, best.data() + bank + j0, disp.data() + bank + j0);
    }
    for_each_target([&] {
      std::vector<std::uint16_t> bm = best, dm = disp;
      merge_banks(bm.data(), dm.data(), len, banks);
      ASSERT_TRUE(std::equal(best1.begin(), best1.end(), bm.begin())) << "trial " << trial;
      ASSERT_TRUE(std::equal(disp1.begin(), disp1.end(), dm.begin())) << "trial " << trial;
    });
  }
}

// Eight pixels decided side by side against select_winner and decide pixel
// by pixel: sums with ties (a narrow range), +inf lanes, pixels of all +inf,
// winners at the window's ends, second bests near the uniqueness bound, and
// every sub-pixel fit. The values must match to the bit.
TEST(Kernels, SelectGroup8MatchesScalar) {
  Rng r;
  const SubpixelFit fits[] = {SubpixelFit::kNone, SubpixelFit::kParabola, SubpixelFit::kSymmetricV};
  const unsigned uniqs[] = {100, 90, 85, 1};
  for (int trial = 0; trial < 3000; ++trial) {
    std::vector<std::uint16_t> s(64);
    std::vector<std::int16_t> lo(8);
    const int range = trial % 3 == 0 ? 6 : trial % 3 == 1 ? 200 : 60000;
    for (int i = 0; i < 8; ++i) {
      lo[i] = static_cast<std::int16_t>(r.uniform(0, 4088));
      const int kind = r.uniform(0, 9);
      for (int k = 0; k < 8; ++k) {
        int v = r.uniform(0, range);
        if (kind == 0) v = kInf;                                  // no candidate
        if (kind == 1 && r.uniform(0, 2) == 0) v = kInf;          // some +inf lanes
        if (kind == 2 && k != 0 && k != 7) v = std::max(v, range / 2);  // the winner at an end
        s[8 * i + k] = static_cast<std::uint16_t>(v);
      }
      if (kind == 3) {  // a second best at the uniqueness bound of 85 %
        const int best = r.uniform(1, 500);
        const int k = r.uniform(0, 7), k2 = (k + 3) % 8;
        for (int j = 0; j < 8; ++j) s[8 * i + j] = static_cast<std::uint16_t>(best * 2 + r.uniform(0, 50));
        s[8 * i + k] = static_cast<std::uint16_t>(best * 85);
        s[8 * i + k2] = static_cast<std::uint16_t>(best * 100 + r.uniform(-1, 1));
      }
    }
    const SubpixelFit fit = fits[trial % 3];
    const unsigned uniq = uniqs[(trial / 3) % 4];
    std::vector<int> d_ref(8), d(8);
    std::vector<float> v_ref(8), v(8);
    select_group8_scalar(s.data(), lo.data(), fit, uniq, d_ref.data(), v_ref.data());
    for_each_target([&] {
      std::fill(d.begin(), d.end(), 12345);
      select_group8(s.data(), lo.data(), fit, uniq, d.data(), v.data());
      ASSERT_EQ(d, d_ref) << "trial " << trial;
      for (int i = 0; i < 8; ++i)
        ASSERT_EQ(std::memcmp(&v[i], &v_ref[i], sizeof(float)), 0)
            << "trial " << trial << " pixel " << i << ": " << v[i] << " against " << v_ref[i];
    });
  }
}

// A row's step inputs in vectors against the pixel-by-pixel definition:
// rows of every length around the vectors' widths, both directions, first
// rows, window starts that jump past int8, and P2 tables the formula gives
// (the vector path) or does not (a table changed at one step: the table
// must win).
TEST(Kernels, StepInputsMatchScalar) {
  Rng r;
  struct P2Params {
    int p1, p2;
    bool adaptive;
    int gradient;
    bool perturb;
  };
  const P2Params sets[] = {{7, 86, true, 16, false},  // the defaults
                           {7, 86, false, 16, false},
                           {1, 120, true, 1, false},
                           {3, 40, true, 1000, false},
                           {7, 86, true, 16, true}};
  for (const P2Params& ps : sets) {
    std::vector<std::uint16_t> table(511);
    p2_table(ps.p1, ps.p2, ps.adaptive, ps.gradient, table.data());
    if (ps.perturb) ++table[255 + 40];  // the step +40 off the formula
    const std::uint16_t* by_step = table.data() + 255;
    const P2Formula f = p2_formula(ps.p1, ps.p2, ps.adaptive, ps.gradient, by_step);
    ASSERT_EQ(f.exact, !ps.perturb) << "p1 " << ps.p1 << " p2 " << ps.p2 << " gradient " << ps.gradient;
    for (int trial = 0; trial < 120; ++trial) {
      const int widths[] = {1, 2, 3, 4, 9, 16, 17, 18, 31, 64, 100, 257};
      const int W = widths[trial % 12];
      std::vector<std::int16_t> lo(W), lo_prev(W);
      std::vector<std::uint8_t> img(W), img_prev(W);
      int a = r.uniform(-20, 300), b = r.uniform(-20, 300);
      for (int x = 0; x < W; ++x) {
        const int jump = r.uniform(0, 15) == 0 ? 250 : 3;
        a = std::clamp(a + r.uniform(-jump, jump), -300, 600);
        b = std::clamp(b + r.uniform(-jump, jump), -300, 600);
        lo[x] = static_cast<std::int16_t>(a);
        lo_prev[x] = static_cast<std::int16_t>(b);
        img[x] = static_cast<std::uint8_t>(r.uniform(0, 255));
        img_prev[x] = static_cast<std::uint8_t>(r.uniform(0, 255));
      }
      const bool has_prev = trial % 5 != 0;
      const StepRow row{lo.data(), has_prev ? lo_prev.data() : lo.data(), img.data(),
                        has_prev ? img_prev.data() : img.data(), W, trial % 2 ? -1 : 1, has_prev};
      std::vector<std::uint32_t> sh_ref(W + 16, 7), p2_ref(W + 16, 7), sh(W + 16), p2(W + 16);
      step_inputs_scalar(row, by_step, sh_ref.data(), p2_ref.data());
      for_each_target([&] {
        std::fill(sh.begin(), sh.end(), 7);
        std::fill(p2.begin(), p2.end(), 7);
        step_inputs(row, by_step, f, sh.data(), p2.data());
        ASSERT_EQ(sh, sh_ref) << "width " << W << " dir " << row.dir;
        ASSERT_EQ(p2, p2_ref) << "width " << W << " dir " << row.dir;
      });
    }
  }
}

// The 8-bit step is the 16-bit one wherever the bounds of byte_paths_fit
// hold: predecessor entries of a window g wide whose candidate lanes are at
// most the largest cost + P2 and whose other lanes are 1024 and more, or
// entries of all +inf (a window without candidates), or path starts; costs
// of candidates up to 62 (census 9x7), kCostOutside or all kInf. Every value
// of 255 or more must come out as 255, every other one exactly, and so must
// the sums of lanes whose four values are below 255.
TEST(Kernels, BytePixelIsPixelPathsBelow255) {
  Rng r;
  const int pad = 64;
  for (int trial = 0; trial < 600; ++trial) {
    const int g = trial % 2 ? 16 : 8;
    const auto p1 = static_cast<std::uint16_t>(r.uniform(1, 20));
    const int p2max = (254 - 62) / 2;  // 62 + 2 P2 < 255
    std::vector<std::vector<std::uint16_t>> wide(4, std::vector<std::uint16_t>(g + 2 * pad, kInf));
    std::vector<std::uint8_t> pred(4 * g), cost8(g), out8(4 * g);
    const std::uint16_t* prev[4];
    std::uint16_t minq[4], p2[4], mins[4];
    std::uint8_t p2n[4];
    int shift[4];
    for (int j = 0; j < 4; ++j) {
      p2[j] = static_cast<std::uint16_t>(r.uniform(p1 + 1, p2max));
      p2n[j] = static_cast<std::uint8_t>(p2[j]);
      shift[j] = r.uniform(0, 9) == 0 ? r.uniform(-100, 100) : r.uniform(-(g + 2), g + 2);
      const int kind = r.uniform(0, 5);  // 0: path start, 1: no candidate, else some
      std::uint16_t* e = wide[j].data() + pad;
      if (kind == 1) {
        for (int k = 0; k < g; ++k) e[k] = kInf;
      } else if (kind >= 2) {
        const int b = r.uniform(0, g - 1), en = r.uniform(b + 1, g);
        for (int k = 0; k < g; ++k)
          e[k] = static_cast<std::uint16_t>(k >= b && k < en ? r.uniform(0, 62 + p2[j]) : 1024 + r.uniform(0, p2[j]));
      }
      minq[j] = kind == 0 ? 0 : *std::min_element(e, e + g);
      if (kind == 0) p2[j] = 0;  // a path start: +inf, minq 0, P2 0
      for (int k = 0; k < g; ++k) pred[j * g + k] = static_cast<std::uint8_t>(std::min<int>(e[k], 255));
      // a shift beyond the pads reads +inf only, as the pad's edge does
      shift[j] = std::clamp(shift[j], -(pad - 1), pad - 1);
      prev[j] = e + shift[j];
    }
    std::vector<std::uint16_t> cost(g);
    const int cost_kind = r.uniform(0, 9);
    for (int k = 0; k < g; ++k) {
      cost[k] = cost_kind == 0 ? kInf : static_cast<std::uint16_t>(r.uniform(0, 7) == 0 ? kCostOutside : r.uniform(0, 62));
      cost8[k] = static_cast<std::uint8_t>(std::min<int>(cost[k], 255));
    }
    std::vector<std::vector<std::uint16_t>> outw(4, std::vector<std::uint16_t>(g));
    std::uint16_t* o[4] = {outw[0].data(), outw[1].data(), outw[2].data(), outw[3].data()};
    std::vector<std::uint16_t> sumw(g), sum8(g);
    pixel_paths_scalar(4, cost.data(), prev, minq, p2, p1, g, o, mins, sumw.data());
    byte_pixel_scalar(g, pred.data(), shift, p2n, static_cast<std::uint8_t>(p1), cost8.data(), out8.data(), sum8.data());
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < g; ++k)
        ASSERT_EQ(int{out8[j * g + k]}, std::min<int>(outw[j][k], 255)) << "path " << j << " lane " << k << " g " << g;
    for (int k = 0; k < g; ++k)
      if (std::all_of(o, o + 4, [&](const std::uint16_t* v) { return v[k] < 255; })) {
        ASSERT_EQ(sum8[k], sumw[k]) << "lane " << k;
      }
  }
}
}  // namespace
}  // namespace sw::core::kern

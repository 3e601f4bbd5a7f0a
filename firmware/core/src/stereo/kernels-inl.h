// Per-target bodies of the matcher's hot kernels (Highway "-inl.h" idiom:
// included once per target by every translation unit that uses them, so the
// sweep and selection loops inline them instead of dispatching per pixel).
// What each computes is defined by its scalar twin in kernels_scalar.cpp.
#if defined(SW_STEREO_KERNELS_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef SW_STEREO_KERNELS_INL_H_
#undef SW_STEREO_KERNELS_INL_H_
#else
#define SW_STEREO_KERNELS_INL_H_
#endif

#include <cmath>

#include <hwy/highway.h>

#include "stereo/kernels.hpp"

HWY_BEFORE_NAMESPACE();
namespace sw::core::kern::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// Windows are multiples of 8 lanes (kUnit): a kernel runs over a window
// in vectors of at most 16 u16 lanes when its width is a multiple of 16,
// else of at most 8, so no vector reads or writes past the window.
using D16 = hn::CappedTag<std::uint16_t, kChunk>;
using DI16 = hn::RebindToSigned<D16>;
using D8 = hn::CappedTag<std::uint16_t, kUnit>;

// 32-bit lane indices 0..15, loaded (Highway 1.0.3's Iota is a scalar loop).
alignas(64) static constexpr std::int32_t kLaneIndex32[kChunk] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};

using D32 = hn::CappedTag<std::uint32_t, kChunk>;
using D32x8 = hn::CappedTag<std::uint32_t, kUnit>;

// Runs body(tag) with the u16 tag for a window of w lanes (see D8).
template <class Body>
HWY_INLINE void WithWindowTag(int w, const Body& body) {
  if (w % kChunk == 0)
    body(D16());
  else
    body(D8());
}

// Hamming costs of one vector of candidates: popcount(left ^ right) of the
// first census word, plus that of the second when there are two.
template <class V>
HWY_INLINE V Hamming(const std::uint32_t* rrev0, const std::uint32_t* rrev1, V l0, V l1, bool two_words) {
  const hn::DFromV<V> d32;
  auto c = hn::PopulationCount(hn::Xor(hn::LoadU(d32, rrev0), l0));
  if (two_words) c = hn::Add(c, hn::PopulationCount(hn::Xor(hn::LoadU(d32, rrev1), l1)));
  return c;
}

// One vector of costs stored as 16-bit lanes.
template <class V>
HWY_INLINE void StoreCosts(V c, std::uint16_t* cost) {
  const hn::DFromV<V> d32;
  const hn::RebindToSigned<decltype(d32)> di32;
  const hn::Rebind<std::uint16_t, decltype(d32)> d16;
  hn::StoreU(hn::DemoteTo(d16, hn::BitCast(di32, c)), d16, cost);
}

template <class DW>
HWY_INLINE void CostWindowOf(DW d32, const std::uint32_t* rrev0, const std::uint32_t* rrev1, std::uint32_t left0,
                             std::uint32_t left1, int words, int w, int valid_begin, int valid_end, std::uint16_t* cost) {
  const hn::RebindToSigned<DW> di32;
  const std::size_t N = hn::Lanes(d32);
  const auto l0 = hn::Set(d32, left0);
  const auto l1 = hn::Set(d32, left1);
  // Lanes outside [valid_begin, valid_end) get kCostOutside by a mask, not
  // by a scalar loop: near the left border that is most of a window.
  const auto first_out = hn::Set(di32, valid_begin - 1);  // inside: k > begin - 1 and k < end
  const auto end = hn::Set(di32, valid_end);
  const auto outside = hn::Set(d32, valid_begin < valid_end ? kCostOutside : kInf);  // see cost_window_scalar
  auto k_idx = hn::Load(di32, kLaneIndex32);
  const auto step = hn::Set(di32, static_cast<std::int32_t>(N));
  for (std::size_t k = 0; k < static_cast<std::size_t>(w); k += N, k_idx = hn::Add(k_idx, step)) {
    const auto inside = hn::And(hn::Gt(k_idx, first_out), hn::Lt(k_idx, end));
    StoreCosts(hn::IfThenElse(hn::RebindMask(d32, inside), Hamming(rrev0 + k, rrev1 + k, l0, l1, words == 2), outside),
               cost + k);
  }
}

HWY_INLINE void CostWindow(const std::uint32_t* rrev0, const std::uint32_t* rrev1, std::uint32_t left0, std::uint32_t left1,
                           int words, int w, int valid_begin, int valid_end, std::uint16_t* cost) {
  if (w % kChunk == 0)
    CostWindowOf(D32(), rrev0, rrev1, left0, left1, words, w, valid_begin, valid_end, cost);
  else
    CostWindowOf(D32x8(), rrev0, rrev1, left0, left1, words, w, valid_begin, valid_end, cost);
}

// CostWindow of a whole window of kWidth = 16 or 8 lanes whose lanes are
// all candidates (the slot sweep's interior pixels), the word count fixed
// at compile time: no lane mask, no test of the word count per pixel. The
// same costs as CostWindow with w = kWidth, valid_begin = 0, valid_end = w.
template <int kWords, int kWidth = kChunk>
HWY_INLINE void CostFull16(const std::uint32_t* rrev0, const std::uint32_t* rrev1, std::uint32_t left0,
                           std::uint32_t left1, std::uint16_t* cost) {
  static_assert(kWidth == kChunk || kWidth == kUnit);
  const hn::CappedTag<std::uint32_t, kWidth> d32;
  const auto l0 = hn::Set(d32, left0), l1 = hn::Set(d32, left1);
  for (std::size_t k = 0; k < static_cast<std::size_t>(kWidth); k += hn::Lanes(d32))
    StoreCosts(Hamming(rrev0 + k, rrev1 + k, l0, l1, kWords == 2), cost + k);
}

// Minimum over the lanes. Highway 1.0.3 reduces 16-bit lanes of a 256-bit
// vector through 32-bit shuffles; halving first lets x86 use PHMINPOSUW,
// whose lane 0 is read directly (Highway's MinOfLanes broadcasts it to
// every lane first, two shuffles that GetLane then undoes).
template <class D>
HWY_INLINE std::uint16_t MinLane(D d, hn::Vec<D> v) {
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_SSE4
  if constexpr (hn::MaxLanes(D()) == 16) {
    const hn::Half<D> dh;
    return static_cast<std::uint16_t>(
        _mm_cvtsi128_si32(_mm_minpos_epu16(hn::Min(hn::LowerHalf(dh, v), hn::UpperHalf(dh, v)).raw)));
  } else if constexpr (hn::MaxLanes(D()) == 8) {
    return static_cast<std::uint16_t>(_mm_cvtsi128_si32(_mm_minpos_epu16(v.raw)));
  }
#endif
#if HWY_TARGET != HWY_SCALAR && !HWY_HAVE_SCALABLE
  if constexpr (hn::MaxLanes(D()) > 8) {
    const hn::Half<D> dh;
    return hn::GetLane(hn::MinOfLanes(dh, hn::Min(hn::LowerHalf(dh, v), hn::UpperHalf(dh, v))));
  }
#endif
  return hn::GetLane(hn::MinOfLanes(d, v));
}

// All paths of one pixel in one pass: the cost is loaded once, the path
// values are summed in registers and the sum stored once. prev[j] points at
// path j's predecessor values (already shifted to this pixel's window);
// a path start is a predecessor of all +inf with minq = 0 and P2 = 0, which
// gives exactly L = C. Writes L of path j to out[j], min to mins[j].
template <int kPaths, class D>
HWY_INLINE void PixelPathsOf(D d, const std::uint16_t* cost, const std::uint16_t* const* prev, const std::uint16_t* minq,
                             const std::uint16_t* p2, std::uint16_t p1, int w, std::uint16_t* const* out,
                             std::uint16_t* mins, std::uint16_t* sum) {
  const std::size_t N = hn::Lanes(d);
  const auto vp1 = hn::Set(d, p1);
  // Running minima live in memory, not in an array of vectors: SVE vector
  // types are sizeless and cannot be array elements.
  alignas(64) std::uint16_t run_min[kPaths][kChunk];
  if (w <= 0) return;  // never (a window has lanes); says that the loop below sets run_min before it reads it
  for (std::size_t k = 0; k < static_cast<std::size_t>(w); k += N) {
    const auto c = hn::LoadU(d, cost + k);
    auto acc = hn::Zero(d);
    for (int j = 0; j < kPaths; ++j) {
      const auto vminq = hn::Set(d, minq[j]);
      const auto jump = hn::SaturatedAdd(vminq, hn::Set(d, p2[j]));
      const std::uint16_t* q = prev[j] + k;
      const auto same = hn::LoadU(d, q);
      const auto lower = hn::SaturatedAdd(hn::LoadU(d, q - 1), vp1);
      const auto upper = hn::SaturatedAdd(hn::LoadU(d, q + 1), vp1);
      const auto t = hn::Min(hn::Min(same, lower), hn::Min(upper, jump));
      const auto l = hn::SaturatedAdd(c, hn::Sub(t, vminq));
      hn::StoreU(l, d, out[j] + k);
      acc = hn::SaturatedAdd(acc, l);
      hn::Store(k == 0 ? l : hn::Min(hn::Load(d, run_min[j]), l), d, run_min[j]);
    }
    hn::StoreU(acc, d, sum + k);
  }
  for (int j = 0; j < kPaths; ++j) mins[j] = MinLane(d, hn::Load(d, run_min[j]));
}

template <int kPaths>
HWY_INLINE void PixelPaths(const std::uint16_t* cost, const std::uint16_t* const* prev, const std::uint16_t* minq,
                           const std::uint16_t* p2, std::uint16_t p1, int w, std::uint16_t* const* out,
                           std::uint16_t* mins, std::uint16_t* sum) {
  if (w % kChunk == 0)
    PixelPathsOf<kPaths>(D16(), cost, prev, minq, p2, p1, w, out, mins, sum);
  else
    PixelPathsOf<kPaths>(D8(), cost, prev, minq, p2, p1, w, out, mins, sum);
}

// Lane indices 0..15, loaded rather than built: Highway 1.0.3's Iota is a
// scalar loop over the lanes, far too slow for a per-pixel kernel.
alignas(64) static constexpr std::int16_t kLaneIndex[kChunk] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};

// Lane indices k, k+1, ... of the vector starting at k.
template <class DI>
HWY_INLINE hn::Vec<DI> LaneIndex(DI di, std::size_t k) {
  return hn::Add(hn::Load(di, kLaneIndex), hn::Set(di, static_cast<std::int16_t>(k)));
}

// Sums of the vector starting at k, +inf on lanes outside [lo, hi).
template <class D>
HWY_INLINE hn::Vec<D> MaskedSum(D d, const std::uint16_t* sums, std::size_t k, int lo, int hi) {
  const hn::RebindToSigned<D> di;
  const auto s = hn::LoadU(d, sums + k);
  const auto idx = LaneIndex(di, k);
  // Highway 1.0.3 has no integer Ge/Le on x86: idx >= lo is idx > lo - 1.
  const auto inside = hn::And(hn::Gt(idx, hn::Set(di, static_cast<std::int16_t>(lo - 1))),
                              hn::Lt(idx, hn::Set(di, static_cast<std::int16_t>(hi))));
  return hn::IfThenElse(hn::RebindMask(d, inside), s, hn::Set(d, kInf));
}

template <class D>
HWY_INLINE Winner SelectWinnerOf(D d, const std::uint16_t* s, int w, int begin, int end) {
  const std::size_t N = hn::Lanes(d);
  auto m = hn::Set(d, kInf);
  for (std::size_t k = 0; k < static_cast<std::size_t>(w); k += N) m = hn::Min(m, MaskedSum(d, s, k, begin, end));
  Winner r{MinLane(d, m), -1, kInf};
  if (r.best == kInf) return r;  // nothing inside [begin, end) is finite
  const auto vbest = hn::Set(d, r.best);
  for (std::size_t k = 0; k < static_cast<std::size_t>(w) && r.index < 0; k += N) {
    const intptr_t i = hn::FindFirstTrue(d, hn::Eq(MaskedSum(d, s, k, begin, end), vbest));
    if (i >= 0) r.index = static_cast<int>(k) + static_cast<int>(i);
  }
  // Second best: the same sums with best-1..best+1 masked out as well.
  auto m2 = hn::Set(d, kInf);
  const hn::RebindToSigned<D> di;
  const auto near_lo = hn::Set(di, static_cast<std::int16_t>(r.index - 2));  // exclusive bounds
  const auto near_hi = hn::Set(di, static_cast<std::int16_t>(r.index + 2));
  for (std::size_t k = 0; k < static_cast<std::size_t>(w); k += N) {
    const auto idx = LaneIndex(di, k);
    const auto near = hn::And(hn::Gt(idx, near_lo), hn::Lt(idx, near_hi));
    m2 = hn::Min(m2, hn::IfThenElse(hn::RebindMask(d, near), hn::Set(d, kInf), MaskedSum(d, s, k, begin, end)));
  }
  r.second = MinLane(d, m2);
  return r;
}

HWY_INLINE Winner SelectWinner(const std::uint16_t* s, int w, int begin, int end) {
  Winner r{};
  WithWindowTag(w, [&](auto d) { r = SelectWinnerOf(d, s, w, begin, end); });
  return r;
}

// Right-view winners from the left-view sums: lane k of this pixel is right
// pixel x - lo - k, stored reversed at j0 + k (see kernels.hpp). Keeps the
// smaller sum (strictly) and its disparity lo + k.
template <class D>
HWY_INLINE void RightMinOf(D d, const std::uint16_t* sums, int w, int begin, int end, int lo, std::uint16_t* best,
                           std::uint16_t* disp) {
  const std::size_t N = hn::Lanes(d);
  for (std::size_t k = 0; k < static_cast<std::size_t>(w); k += N) {
    const auto s = MaskedSum(d, sums, k, begin, end);
    const auto old = hn::LoadU(d, best + k);
    const auto m = hn::Min(s, old);
    const auto better = hn::Not(hn::Eq(m, old));  // s < old, without unsigned Lt (absent in 1.0.3)
    hn::StoreU(m, d, best + k);
    const hn::RebindToSigned<D> di;
    const auto dk = hn::BitCast(d, LaneIndex(di, static_cast<std::size_t>(lo) + k));
    hn::StoreU(hn::IfThenElse(better, dk, hn::LoadU(d, disp + k)), d, disp + k);
  }
}

HWY_INLINE void RightMin(const std::uint16_t* sums, int w, int begin, int end, int lo, std::uint16_t* best,
                         std::uint16_t* disp) {
  WithWindowTag(w, [&](auto d) { RightMinOf(d, sums, w, begin, end, lo, best, disp); });
}

// Per winning lane i: all ones on lanes i-1..i+1, the lanes the uniqueness
// test leaves out of the second best.
struct NearMasks {
  alignas(64) std::uint16_t m[kChunk][kChunk];
  constexpr NearMasks() : m{} {
    for (int i = 0; i < kChunk; ++i)
      for (int k = 0; k < kChunk; ++k) m[i][k] = (k >= i - 1 && k <= i + 1) ? kInf : 0;
  }
};
alignas(64) static constexpr NearMasks kNearMaskTable{};
static constexpr const std::uint16_t (&kNearMask)[kChunk][kChunk] = kNearMaskTable.m;

// merge_banks (kernels.hpp).
HWY_INLINE void MergeBanks(std::uint16_t* best, std::uint16_t* disp, std::size_t len, int banks) {
  const hn::ScalableTag<std::uint16_t> d;
  const std::size_t N = hn::Lanes(d);
  std::size_t j = 0;
  for (; j + N <= len; j += N) {
    auto b0 = hn::LoadU(d, best + j), d0 = hn::LoadU(d, disp + j);
    for (int k = 1; k < banks; ++k) {
      const auto bb = hn::LoadU(d, best + k * len + j), db = hn::LoadU(d, disp + k * len + j);
      // bb < b0 or (bb == b0 and db < d0), without unsigned Lt (absent in Highway 1.0.3)
      const auto below = hn::Not(hn::Eq(hn::Min(bb, b0), b0));
      const auto tie_below = hn::And(hn::Eq(bb, b0), hn::Not(hn::Eq(hn::Min(db, d0), d0)));
      d0 = hn::IfThenElse(hn::Or(below, tie_below), db, d0);
      b0 = hn::Min(bb, b0);
    }
    hn::StoreU(b0, d, best + j);
    hn::StoreU(d0, d, disp + j);
  }
  for (; j < len; ++j)
    for (int k = 1; k < banks; ++k) {
      const std::uint16_t bb = best[k * len + j], db = disp[k * len + j];
      if (bb < best[j] || (bb == best[j] && db < disp[j])) {
        best[j] = bb;
        disp[j] = db;
      }
    }
}

#if HWY_TARGET != HWY_SCALAR && !HWY_HAVE_SCALABLE
// RightMin of a whole window of kWidth = 8 or 16 lanes (every lane a
// candidate); returns the sums it loaded.
template <int kWidth>
HWY_INLINE hn::Vec<hn::CappedTag<std::uint16_t, kWidth>> RightMinFull(const std::uint16_t* sums, int lo,
                                                                     std::uint16_t* best, std::uint16_t* disp) {
  using DW = hn::CappedTag<std::uint16_t, kWidth>;
  const DW d;
  const hn::RebindToSigned<DW> di;
  const auto s = hn::LoadU(d, sums);
  const auto old = hn::LoadU(d, best);
  const auto m = hn::Min(s, old);
  const auto better = hn::Not(hn::Eq(m, old));
  hn::StoreU(m, d, best);
  hn::StoreU(hn::IfThenElse(better, hn::BitCast(d, LaneIndex(di, static_cast<std::size_t>(lo))), hn::LoadU(d, disp)), d,
             disp);
  return s;
}
#endif

// RightMin, then SelectWinner, of a whole window of kWidth = 8 or 16 lanes
// (every lane a candidate) from one load of the sums: the common case of
// the slot sweep. Same results as the two kernels with w = kWidth,
// begin = 0, end = kWidth.
template <int kWidth>
HWY_INLINE Winner SelectFull(const std::uint16_t* sums, int lo, std::uint16_t* best, std::uint16_t* disp) {
  static_assert(kWidth == kChunk || kWidth == kUnit);
#if HWY_TARGET != HWY_SCALAR && !HWY_HAVE_SCALABLE
  using DW = hn::CappedTag<std::uint16_t, kWidth>;
  if constexpr (hn::MaxLanes(DW()) >= static_cast<std::size_t>(kWidth)) {
    const DW d;
    const auto s = RightMinFull<kWidth>(sums, lo, best, disp);
    Winner r{MinLane(d, s), -1, kInf};
    if (r.best == kInf) return r;
    r.index = static_cast<int>(hn::FindFirstTrue(d, hn::Eq(s, hn::Set(d, r.best))));
    // kInf is all ones: OR-ing the winner's neighbourhood mask excludes it
    r.second = MinLane(d, hn::Or(s, hn::Load(d, kNearMask[r.index & (kChunk - 1)])));  // (index < kWidth)
    return r;
  }
#endif
  RightMin(sums, kWidth, 0, kWidth, lo, best, disp);
  return SelectWinner(sums, kWidth, 0, kWidth);
}

HWY_INLINE Winner SelectFull16(const std::uint16_t* sums, int lo, std::uint16_t* best, std::uint16_t* disp) {
  return SelectFull<kChunk>(sums, lo, best, disp);
}
HWY_INLINE Winner SelectFull8(const std::uint16_t* sums, int lo, std::uint16_t* best, std::uint16_t* disp) {
  return SelectFull<kUnit>(sums, lo, best, disp);
}

#if HWY_TARGET != HWY_SCALAR && !HWY_HAVE_SCALABLE
inline constexpr bool kHasGroup8 = true;

// Lanes of 32 or 64 bits of x and y interleaved (as InterleaveLower/Upper),
// seen as u16.
template <class DW, bool kUpper>
HWY_INLINE hn::Vec<D8> Interleave(hn::Vec<D8> x, hn::Vec<D8> y) {
  const D8 d;
  const DW dw;
  if constexpr (kUpper)
    return hn::BitCast(d, hn::InterleaveUpper(dw, hn::BitCast(dw, x), hn::BitCast(dw, y)));
  else
    return hn::BitCast(d, hn::InterleaveLower(dw, hn::BitCast(dw, x), hn::BitCast(dw, y)));
}

// The decision (decide) of four pixels, in 32-bit lanes: their winners'
// sums, second bests, neighbours' sums and lanes, window starts.
template <class DI>
HWY_INLINE void DecideFour(DI di, SubpixelFit fit, unsigned uniq, hn::Vec<DI> best, hn::Vec<DI> second, hn::Vec<DI> cm,
                           hn::Vec<DI> cp, hn::Vec<DI> idx, hn::Vec<DI> lo, int* dout, float* vout) {
  const hn::Rebind<float, DI> df;
  const auto inf = hn::Set(di, kInf);
  const auto unique = hn::Or(hn::Eq(second, inf), hn::Not(hn::Gt(hn::Mul(hn::Set(di, 100), best),
                                                                   hn::Mul(hn::Set(di, static_cast<int>(uniq)), second))));
  const auto ok = hn::And(hn::Not(hn::Eq(best, inf)), unique);
  const auto d = hn::Add(lo, idx);
  auto v = hn::ConvertTo(df, d);
  if (fit != SubpixelFit::kNone) {
    // subpixel_offset where both neighbours are in the window (1 <= idx <= 6)
    const auto den = fit == SubpixelFit::kParabola ? hn::Sub(hn::Add(cm, cp), hn::Add(best, best)) : hn::Sub(hn::Max(cm, cp), best);
    const auto use = hn::And(hn::And(hn::Gt(den, hn::Zero(di)), hn::Gt(idx, hn::Zero(di))), hn::Lt(idx, hn::Set(di, 7)));
    const auto den2 = hn::Max(hn::Add(den, den), hn::Set(di, 1));  // divided only where used
    const auto frac = hn::Div(hn::ConvertTo(df, hn::Sub(cm, cp)), hn::ConvertTo(df, den2));
    v = hn::Add(v, hn::IfThenElseZero(hn::RebindMask(df, use), frac));
  }
  hn::StoreU(hn::IfThenElse(ok, d, hn::Set(di, -1)), di, dout);
  hn::StoreU(hn::IfThenElse(hn::RebindMask(df, ok), v, hn::Set(df, HUGE_VALF)), df, vout);
}

HWY_INLINE void SelectGroup8(const std::uint16_t* s, const std::int16_t* lo, SubpixelFit fit, unsigned uniq, int* dout,
                             float* vout) {
  const D8 d;
  using V = hn::Vec<D8>;
  using D8x32 = hn::Repartition<std::uint32_t, D8>;
  using D8x64 = hn::Repartition<std::uint64_t, D8>;
  // Transposed: t[k] holds lane k of pixels 0..7.
  V r[8], a[8], t[8];
  for (int i = 0; i < 8; ++i) r[i] = hn::LoadU(d, s + kUnit * i);
  for (int i = 0; i < 8; i += 2) {
    a[i] = hn::InterleaveLower(d, r[i], r[i + 1]);  // pixels i, i+1 at lanes 0..3
    a[i + 1] = hn::InterleaveUpper(d, r[i], r[i + 1]);  // ... at lanes 4..7
  }
  V b[8];
  for (int h = 0; h < 8; h += 4) {  // pixels 0..3, then 4..7
    b[h] = Interleave<D8x32, false>(a[h], a[h + 2]);       // lanes 0, 1
    b[h + 1] = Interleave<D8x32, true>(a[h], a[h + 2]);    // lanes 2, 3
    b[h + 2] = Interleave<D8x32, false>(a[h + 1], a[h + 3]);  // lanes 4, 5
    b[h + 3] = Interleave<D8x32, true>(a[h + 1], a[h + 3]);   // lanes 6, 7
  }
  for (int k = 0; k < 8; k += 2) {
    t[k] = Interleave<D8x64, false>(b[k / 2], b[k / 2 + 4]);
    t[k + 1] = Interleave<D8x64, true>(b[k / 2], b[k / 2 + 4]);
  }
  V best = t[0];
  for (int k = 1; k < 8; ++k) best = hn::Min(best, t[k]);
  V idx = hn::Set(d, 7);  // the first lane holding the minimum
  for (int k = 6; k >= 0; --k) idx = hn::IfThenElse(hn::Eq(t[k], best), hn::Set(d, static_cast<std::uint16_t>(k)), idx);
  V at[8];  // all ones where the winner is lane k
  for (int k = 0; k < 8; ++k) at[k] = hn::VecFromMask(d, hn::Eq(idx, hn::Set(d, static_cast<std::uint16_t>(k))));
  // the second best: lanes idx - 1 .. idx + 1 left out by OR-ing them to kInf
  V second = hn::Or(t[0], hn::Or(at[0], at[1]));
  for (int k = 1; k < 7; ++k) second = hn::Min(second, hn::Or(t[k], hn::Or(hn::Or(at[k - 1], at[k]), at[k + 1])));
  second = hn::Min(second, hn::Or(t[7], hn::Or(at[6], at[7])));
  V cm = hn::And(t[0], at[1]), cp = hn::And(t[7], at[6]);  // the winner's neighbours' sums
  for (int k = 1; k < 7; ++k) {
    cm = hn::Or(cm, hn::And(t[k], at[k + 1]));
    cp = hn::Or(cp, hn::And(t[k], at[k - 1]));
  }
  const hn::Half<D8> dh;
  const hn::Rebind<std::int32_t, decltype(dh)> di;
  const hn::Rebind<std::int16_t, decltype(dh)> dl;
  auto lower = [&](V v) { return hn::PromoteTo(di, hn::LowerHalf(dh, v)); };
  auto upper = [&](V v) { return hn::PromoteTo(di, hn::UpperHalf(dh, v)); };
  const std::size_t n = hn::Lanes(di);
  DecideFour(di, fit, uniq, lower(best), lower(second), lower(cm), lower(cp), lower(idx),
             hn::PromoteTo(di, hn::LoadU(dl, lo)), dout, vout);
  DecideFour(di, fit, uniq, upper(best), upper(second), upper(cm), upper(cp), upper(idx),
             hn::PromoteTo(di, hn::LoadU(dl, lo + n)), dout + n, vout + n);
}
#else
inline constexpr bool kHasGroup8 = false;
#endif

}  // namespace sw::core::kern::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // SW_STEREO_KERNELS_INL_H_

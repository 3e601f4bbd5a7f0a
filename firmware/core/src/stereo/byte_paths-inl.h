// Per-target body of the 8-bit path step (Highway "-inl.h" idiom): one
// pixel's four paths of a sweep, each a group of G = 8 or 16 byte lanes, in
// vectors of 16 or 32 bytes (whole groups per vector, a group never
// straddles a 128-bit block, so the window shifts are in-block byte
// shuffles). What it computes is defined by byte_pixel_scalar
// (kernels_scalar.cpp); the byte sweep (byte_sweep.cpp) inlines it.
#if defined(SW_STEREO_BYTE_PATHS_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef SW_STEREO_BYTE_PATHS_INL_H_
#undef SW_STEREO_BYTE_PATHS_INL_H_
#else
#define SW_STEREO_BYTE_PATHS_INL_H_
#endif

#include <algorithm>
#include <cstring>

#include <hwy/highway.h>

#include "stereo/kernels.hpp"

HWY_BEFORE_NAMESPACE();
namespace sw::core::kern::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

#if HWY_TARGET != HWY_SCALAR
// Vectors of 32 bytes where the target has them (x86: AVX2 and up; a
// 256-bit op costs what a 128-bit one does), else 16 (NEON, SVE, SSE).
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_AVX2
inline constexpr std::size_t kByteVecBytes = 32;
#else
inline constexpr std::size_t kByteVecBytes = 16;
#endif
using DN = hn::CappedTag<std::uint8_t, kByteVecBytes>;
inline constexpr bool kHasBytePaths = true;
#else
inline constexpr bool kHasBytePaths = false;
#endif

// The sweep keeps path values as headroom h = 255 - L (0 = +inf): a byte
// shuffle returns 0 for an index with its top bit set, so a lane read from
// outside its predecessor's window comes out +inf with no mask; minima
// become maxima and saturating additions saturating subtractions.
//
// Per-byte tables of the four groups (4 G bytes), indexed by the byte's
// position p: its group p / G, its lane p % G, the mask that turns a lane
// index into a shuffle index (ByteRead), and for r = 1, 2, 4, 8 the lane
// r further on, cyclic within the group (the rotations that reduce a group
// to its maximum).
template <int G>
struct ByteTables {
  alignas(64) std::uint8_t group[4 * G];
  alignas(64) std::uint8_t lane[4 * G];
  alignas(64) std::uint8_t index_mask[4 * G];
  alignas(64) std::uint8_t rot[4][4 * G];
  alignas(64) std::uint8_t last[4 * G];  // 0xFF on the horizontal path's group (3)
  constexpr ByteTables() : group{}, lane{}, index_mask{}, rot{}, last{} {
    for (int p = 0; p < 4 * G; ++p) {
      const int base = p % 16 - p % G;  // where the byte's group starts in its 128-bit block
      group[p] = static_cast<std::uint8_t>(p / G);
      lane[p] = static_cast<std::uint8_t>(p % G);
      index_mask[p] = static_cast<std::uint8_t>(0x80 | (base + G - 1));
      for (int i = 0; i < 4; ++i) rot[i][p] = static_cast<std::uint8_t>(base + (p % G + (1 << i)) % G);
      last[p] = p / G == 3 ? 0xFF : 0;
    }
  }
};
template <int G>
inline constexpr ByteTables<G> kByteTables{};

#if HWY_TARGET != HWY_SCALAR
// The window shifts (lo - lo_q of each group's predecessor, saturated to
// int8) and P2 of the four groups, one byte each, spread over their groups'
// bytes of vector v (bytes v N .. v N + N - 1 of the 4 G).
template <int G>
HWY_INLINE hn::Vec<DN> SpreadBytes(DN d, std::size_t v, std::uint32_t four) {
  const hn::Repartition<std::uint32_t, DN> d32;
  return hn::TableLookupBytes(hn::BitCast(d, hn::Set(d32, four)), hn::Load(d, kByteTables<G>.group + v * hn::Lanes(d)));
}

// Lane idx of each group of raw (idx as int8), 0 (+inf) where idx < 0 or
// idx >= G. Adding 128 - G with unsigned saturation sets the top bit of
// exactly the indices outside [0, G) and makes an inside one 128 - G + idx,
// whose low bits are idx + 16 - G: the mask of a group that starts at byte
// b of its block, 0x80 | (b + G - 1), keeps the top bit and turns those
// low bits into b + idx (for G = 8: 0x87 keeps idx, 0x8F gives 8 + idx), a
// shuffle index below 16 (as every target reads it) or one with its top
// bit set. (A function, not a lambda: SVE vectors cannot be captured.)
template <int G>
HWY_INLINE hn::Vec<DN> ByteRead(DN d, hn::Vec<DN> raw, hn::Vec<hn::RebindToSigned<DN>> idx, hn::Vec<DN> index_mask) {
  const auto u = hn::SaturatedAdd(hn::BitCast(d, idx), hn::Set(d, static_cast<std::uint8_t>(128 - G)));
  return hn::TableLookupBytesOr0(raw, hn::And(u, index_mask));
}

// Vector v of one pixel's step, in headroom. `raw`: the four groups'
// predecessor values (as stored: a group's G values, 0 = +inf),
// `shifts`/`p2s`: four bytes each (see SpreadBytes), `cost`: the pixel's G
// costs' headroom repeated in every group (0 = outside). Returns the
// groups' new values.
template <int G>
HWY_INLINE hn::Vec<DN> ByteStep(DN d, std::size_t v, hn::Vec<DN> raw, std::uint32_t shifts, std::uint32_t p2s,
                                  hn::Vec<DN> vp1, hn::Vec<DN> cost) {
  const hn::RebindToSigned<DN> di;
  const std::size_t at = v * hn::Lanes(d);
  const ByteTables<G>& t = kByteTables<G>;
  // 255 - minq of each group, in all its lanes
  auto m = raw;
  for (int i = 0; (1 << i) < G; ++i) m = hn::Max(m, hn::TableLookupBytes(m, hn::Load(d, t.rot[i] + at)));
  // lane k of a group reads its predecessor's lane k + shift (+-1): outside
  // [0, G) that is +inf, for any shift
  const auto k_plus_s = hn::SaturatedAdd(hn::BitCast(di, hn::Load(d, t.lane + at)), hn::BitCast(di, SpreadBytes<G>(d, v, shifts)));
  const auto index_mask = hn::Load(d, t.index_mask + at);
  const auto one = hn::Set(di, 1);
  const auto same = ByteRead<G>(d, raw, k_plus_s, index_mask);
  // P1 taken off before the shuffles, once for both neighbours (a lane read
  // from outside the window is 0 either way)
  const auto raw_p1 = hn::SaturatedSub(raw, vp1);
  const auto lower = ByteRead<G>(d, raw_p1, hn::SaturatedSub(k_plus_s, one), index_mask);
  const auto upper = ByteRead<G>(d, raw_p1, hn::SaturatedAdd(k_plus_s, one), index_mask);
  const auto jump = hn::SaturatedSub(m, SpreadBytes<G>(d, v, p2s));
  const auto best = hn::Max(hn::Max(same, lower), hn::Max(upper, jump));
  return hn::SaturatedSub(cost, hn::Sub(m, best));  // best <= m: no wrap
}

// The pixel's G costs in every group of a vector.
template <int G>
HWY_INLINE hn::Vec<DN> RepeatCost(DN d, const std::uint8_t* cost) {
  if constexpr (G == 8) {
    const hn::Repartition<std::uint64_t, DN> d64;
    std::uint64_t c;
    std::memcpy(&c, cost, 8);
    return hn::BitCast(d, hn::Set(d64, c));
  } else {
    static_assert(G == 16);
    return hn::LoadDup128(d, cost);
  }
}

// sum[k] = the four groups' lane k added in 16 bits (4 x 255 minus their
// headroom), from the step's values stored at `l` (4 G bytes).
template <int G>
HWY_INLINE void ByteSum(const std::uint8_t* l, std::uint16_t* sum) {
  const hn::CappedTag<std::uint16_t, G> d16;
  const hn::Rebind<std::uint8_t, decltype(d16)> d8;
  for (std::size_t k = 0; k < static_cast<std::size_t>(G); k += hn::Lanes(d16)) {
    auto s = hn::PromoteTo(d16, hn::LoadU(d8, l + k));
    for (int j = 1; j < 4; ++j) s = hn::Add(s, hn::PromoteTo(d16, hn::LoadU(d8, l + j * G + k)));
    hn::StoreU(hn::Sub(hn::Set(d16, 4 * 255), s), d16, sum + k);
  }
}

// One pixel's step of the four paths, in headroom (see ByteTables),
// stored to `out` (4 G bytes) and summed into `sum` (G lanes, path values): the groups' predecessors at `pred` (aligned),
// except that of the horizontal path (group 3), which is the last vector of
// the previous pixel's step, `prev_last`; returns this pixel's last vector.
// (A kernel test passes the same vector it loaded, the sweep the previous
// result kept in a register.)
template <int G>
HWY_INLINE hn::Vec<DN> BytePixel(DN d, const std::uint8_t* pred, hn::Vec<DN> prev_last, std::uint32_t shifts,
                                   std::uint32_t p2s, hn::Vec<DN> vp1, const std::uint8_t* cost, std::uint8_t* out,
                                   std::uint16_t* sum) {
  const std::size_t N = hn::Lanes(d);
  const std::size_t V = 4 * G / N;  // vectors a pixel: 1, 2 or 4
  const auto last = hn::MaskFromVec(hn::Load(d, kByteTables<G>.last + (V - 1) * N));
  const auto c = RepeatCost<G>(d, cost);
  for (std::size_t v = 0; v < V; ++v) {
    auto raw = hn::Load(d, pred + v * N);
    if (v == V - 1) raw = hn::IfThenElse(last, prev_last, raw);
    const auto l = ByteStep<G>(d, v, raw, shifts, p2s, vp1, c);
    if (v == V - 1) prev_last = l;
    hn::Store(l, d, out + v * N);
  }
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_AVX2
  if constexpr (G == 8 && hn::MaxLanes(DN()) == 32) {
    // All four groups of 8 in the one vector (groups 0 and 1 in the low
    // 128-bit block, 2 and 3 in the high one), added in registers (the
    // loads of ByteSum wait for the store): a shuffle puts lane k of the
    // block's two groups side by side, PMADDUBSW adds each such pair into
    // 16 bits, and the blocks' halves add the other pair (5 operations;
    // widening both halves first took 7).
    alignas(32) static constexpr std::uint8_t kPairs[32] = {0, 8, 1, 9, 2, 10, 3, 11, 4, 12, 5, 13, 6, 14, 7, 15,
                                                            0, 8, 1, 9, 2, 10, 3, 11, 4, 12, 5, 13, 6, 14, 7, 15};
    const hn::Repartition<std::uint16_t, DN> d16;
    const hn::Half<decltype(d16)> d16h;
    const auto side_by_side = hn::TableLookupBytes(prev_last, hn::Load(d, kPairs));
    const hn::Vec<decltype(d16)> pairs{_mm256_maddubs_epi16(side_by_side.raw, _mm256_set1_epi8(1))};
    hn::StoreU(hn::Sub(hn::Set(d16h, 4 * 255), hn::Add(hn::LowerHalf(d16h, pairs), hn::UpperHalf(d16h, pairs))), d16h, sum);
    return prev_last;
  }
#endif
  ByteSum<G>(out, sum);
  return prev_last;
}
#endif

// A row's step inputs (step_inputs_scalar) in vectors of pixels whose four
// predecessors are inside the image, one 32-bit lane a pixel: this takes
// the scalar work of the shifts and P2s (about half the instructions of a
// pixel's step) out of the paths' loop, whose instruction count bounds the
// sweep.
template <class DI>
HWY_INLINE hn::Vec<DI> ShiftBytes(DI di, hn::Vec<DI> lo, const std::int16_t* q) {
  const hn::Rebind<std::int16_t, DI> d16;
  const auto s = hn::Sub(lo, hn::PromoteTo(di, hn::LoadU(d16, q)));
  return hn::And(hn::Min(hn::Max(s, hn::Set(di, -128)), hn::Set(di, 127)), hn::Set(di, 0xFF));
}

// P2Formula::at of the steps from the predecessors' intensities at q.
template <class DI>
HWY_INLINE hn::Vec<DI> P2Bytes(DI di, const P2Formula& f, hn::Vec<DI> ix, const std::uint8_t* q) {
  const hn::Rebind<std::uint8_t, DI> d8;
  const hn::Rebind<float, DI> df;
  const auto a = hn::ConvertTo(df, hn::Abs(hn::Sub(ix, hn::PromoteTo(di, hn::LoadU(d8, q)))));
  const auto quotient = hn::Div(hn::Set(df, f.num), hn::Add(hn::Set(df, f.den), hn::Mul(hn::Set(df, f.slope), a)));
  return hn::Max(hn::ConvertTo(di, quotient), hn::Set(di, f.least));
}

// Four vectors of bytes (in the low byte of each lane) packed into one.
template <class DI>
HWY_INLINE hn::Vec<hn::RebindToUnsigned<DI>> PackFour(DI /*di*/, hn::Vec<DI> b0, hn::Vec<DI> b1, hn::Vec<DI> b2,
                                                      hn::Vec<DI> b3) {
  const hn::RebindToUnsigned<DI> du;
  return hn::Or(hn::Or(hn::BitCast(du, b0), hn::ShiftLeft<8>(hn::BitCast(du, b1))),
                hn::Or(hn::ShiftLeft<16>(hn::BitCast(du, b2)), hn::ShiftLeft<24>(hn::BitCast(du, b3))));
}

HWY_INLINE void StepInputs(const StepRow& r, const std::uint16_t* p2_by_step, const P2Formula& f, std::uint32_t* shifts,
                           std::uint32_t* p2s) {
  const int W = r.width;
  int x = 0;
  if (r.has_prev_row && f.exact && W > 2) {
    step_inputs_pixel(r, p2_by_step, x++, shifts, p2s);
    const hn::ScalableTag<std::int32_t> di;
    const hn::RebindToUnsigned<decltype(di)> du;
    const hn::Rebind<std::int16_t, decltype(di)> d16;
    const hn::Rebind<std::uint8_t, decltype(di)> d8;
    const int N = static_cast<int>(hn::Lanes(di));
    for (; x + N <= W - 1; x += N) {  // x - 1 .. x + N within the row
      const auto lo = hn::PromoteTo(di, hn::LoadU(d16, r.lo + x));
      hn::StoreU(PackFour(di, ShiftBytes(di, lo, r.lo_prev + x - 1), ShiftBytes(di, lo, r.lo_prev + x),
                          ShiftBytes(di, lo, r.lo_prev + x + 1), ShiftBytes(di, lo, r.lo + x - r.dir)),
                 du, shifts + x);
      const auto ix = hn::PromoteTo(di, hn::LoadU(d8, r.img + x));
      hn::StoreU(PackFour(di, P2Bytes(di, f, ix, r.img_prev + x - 1), P2Bytes(di, f, ix, r.img_prev + x),
                          P2Bytes(di, f, ix, r.img_prev + x + 1), P2Bytes(di, f, ix, r.img + x - r.dir)),
                 du, p2s + x);
    }
  }
  for (; x < W; ++x) step_inputs_pixel(r, p2_by_step, x, shifts, p2s);
}

}  // namespace sw::core::kern::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // SW_STEREO_BYTE_PATHS_INL_H_

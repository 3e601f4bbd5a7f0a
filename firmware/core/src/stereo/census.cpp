// Census transform, SIMD kernel: one pixel per 8-bit lane. The code's bits
// are built in four byte planes (bits 0-7, 8-15, 16-23, 24-30), one compare
// per window offset and lane, and interleaved into 32-bit codes on the
// store. Bit order is that of census_words(), identical to the scalar twin:
// the first offset ends up in the highest bit. (One pixel per 32-bit lane,
// the earlier layout, did a quarter of the work per instruction.)
#include "census_window.hpp"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "stereo/census.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace sw::core::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// The bits of offsets [k0, k1) (bit n - 1 - k for offset k) that fall into
// one byte plane: bit value 1 << ((n - 1 - k) & 7) where neighbour < centre.
template <class D>
HWY_INLINE hn::Vec<D> PlaneBits(D d, const std::uint8_t* at, hn::Vec<D> c, const std::ptrdiff_t* off, int k0, int k1,
                                int n) {
  const auto zero = hn::Zero(d);
  auto plane = zero;
  for (int k = k0; k < k1; ++k) {
    const auto v = hn::LoadU(d, at + off[k]);
    // v < c exactly where c - v (saturating) is not zero: u8 has no Lt here
    const auto not_less = hn::Eq(hn::SaturatedSub(c, v), zero);
    const auto bit = hn::Set(d, static_cast<std::uint8_t>(1u << ((n - 1 - k) & 7)));
    plane = hn::Or(plane, hn::IfThenZeroElse(not_less, bit));
  }
  return plane;
}

// One output row of one census word. `centre` points at the padded row of
// the centre pixels (already offset by rx), `stride` is the padded stride.
void CensusRow(const std::uint8_t* centre, std::size_t stride, const detail::Offset* offs, int n_offs,
               int width, std::uint32_t* out) {
  const hn::CappedTag<std::uint8_t, 32> d8;
  const std::size_t N = hn::Lanes(d8);
  std::ptrdiff_t off[32];
  for (int k = 0; k < n_offs; ++k)
    off[k] = static_cast<std::ptrdiff_t>(offs[k].dy) * static_cast<std::ptrdiff_t>(stride) + offs[k].dx;
  // offsets [first(p), first(p + 1)) land in byte plane p
  auto first = [n_offs](int p) { return std::clamp(n_offs - 8 * p, 0, n_offs); };
  auto codes_at = [&](std::size_t x) {
    const std::uint8_t* at = centre + x;
    const auto c = hn::LoadU(d8, at);
    const auto p0 = PlaneBits(d8, at, c, off, first(1), first(0), n_offs);
    const auto p1 = PlaneBits(d8, at, c, off, first(2), first(1), n_offs);
    const auto p2 = PlaneBits(d8, at, c, off, first(3), first(2), n_offs);
    const auto p3 = PlaneBits(d8, at, c, off, first(4), first(3), n_offs);
    // little-endian bytes of each 32-bit code: plane 0 lowest
    hn::StoreInterleaved4(p0, p1, p2, p3, d8, reinterpret_cast<std::uint8_t*>(out + x));
  };
  const auto w = static_cast<std::size_t>(width);
  std::size_t x = 0;
  for (; x + N <= w; x += N) codes_at(x);
  if (x == w) return;
  // The last partial vector: a whole one ending at the row's end, which
  // writes the overlap again with the same codes (the scalar twin took a
  // third of the stage at 1.6 MP, where rows end 16 pixels into a vector).
  if (w >= N)
    codes_at(w - N);
  else
    detail::census_row_scalar(centre, stride, offs, n_offs, static_cast<int>(x), width, out);
}

}  // namespace sw::core::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace sw::core {
HWY_EXPORT(CensusRow);

CensusImage census(const Gray8& img, CensusWindow window) {
  const int rx = detail::census_radius_x(window), ry = detail::census_radius_y(window);
  // The padded copy is wider by one vector so that the last partial vector
  // of a row reads initialised bytes (values there are never stored).
  const Gray8 padded = detail::pad_replicate(img, rx, ry);
  const auto words = detail::census_words(window);
  CensusImage out;
  out.words = static_cast<int>(words.size());
  for (std::size_t k = 0; k < words.size(); ++k) {
    Plane<std::uint32_t>& plane = out.w[k];
    plane.reset(img.width(), img.height(), PlaneInit::kPixelsWritten);  // CensusRow writes every pixel
    for (int y = 0; y < img.height(); ++y) {
      HWY_DYNAMIC_DISPATCH(CensusRow)(padded.row(y + ry) + rx, padded.stride(), words[k].data(),
                                      static_cast<int>(words[k].size()), img.width(), plane.row(y));
    }
  }
  return out;
}
}  // namespace sw::core
#endif

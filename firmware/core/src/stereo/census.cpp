// Census transform, SIMD kernel: 32-bit lanes, one pixel per lane; for every
// window offset, load the neighbours, compare with the centres, shift the
// bit in. Bit order is that of census_words(), identical to the scalar twin.
#include "census_window.hpp"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "stereo/census.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace sw::core::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// One output row of one census word. `centre` points at the padded row of
// the centre pixels (already offset by rx), `stride` is the padded stride,
// `out` has room for a whole vector past `width` (Plane's row padding).
void CensusRow(const std::uint8_t* centre, std::size_t stride, const detail::Offset* offs, int n_offs,
               int width, std::uint32_t* out) {
  const hn::ScalableTag<std::uint32_t> d32;
  const hn::Rebind<std::uint8_t, decltype(d32)> d8;
  const std::size_t N = hn::Lanes(d32);
  const auto one = hn::Set(d32, 1u);
  const auto zero = hn::Zero(d32);
  for (std::size_t x = 0; x < static_cast<std::size_t>(width); x += N) {
    const auto c = hn::PromoteTo(d32, hn::LoadU(d8, centre + x));
    auto code = zero;
    for (int k = 0; k < n_offs; ++k) {
      const std::ptrdiff_t off = static_cast<std::ptrdiff_t>(offs[k].dy) * static_cast<std::ptrdiff_t>(stride) + offs[k].dx;
      const auto v = hn::PromoteTo(d32, hn::LoadU(d8, centre + static_cast<std::ptrdiff_t>(x) + off));
      code = hn::Or(hn::ShiftLeft<1>(code), hn::IfThenElse(hn::Lt(v, c), one, zero));
    }
    hn::StoreU(code, d32, out + x);
  }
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
    plane.reset(img.width(), img.height());
    for (int y = 0; y < img.height(); ++y) {
      HWY_DYNAMIC_DISPATCH(CensusRow)(padded.row(y + ry) + rx, padded.stride(), words[k].data(),
                                      static_cast<int>(words[k].size()), img.width(), plane.row(y));
    }
  }
  return out;
}
}  // namespace sw::core
#endif

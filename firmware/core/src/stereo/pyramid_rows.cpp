// pyramid_rows.hpp, written once with Highway: 2N bytes of each row read as
// N 16-bit lanes, whose low and high bytes are the pair to add (x86 and
// ARM are little-endian), so no shuffle is needed.
#include "stereo/pyramid_rows.hpp"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "stereo/pyramid_rows.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#if HWY_ONCE
namespace sw::core::pyramid_rows {
void halve_row_scalar(const std::uint8_t* a, const std::uint8_t* b, int x0, int x1, std::uint8_t* out) {
  for (int x = x0; x < x1; ++x)
    out[x] = static_cast<std::uint8_t>((a[2 * x] + a[2 * x + 1] + b[2 * x] + b[2 * x + 1] + 2) >> 2);
}
}  // namespace sw::core::pyramid_rows
#endif

HWY_BEFORE_NAMESPACE();
namespace sw::core::pyramid_rows::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

void HalveRow(const std::uint8_t* a, const std::uint8_t* b, int w, std::uint8_t* out) {
#if HWY_TARGET == HWY_SCALAR
  halve_row_scalar(a, b, 0, w, out);  // one lane: no byte pairs to reinterpret
#else
  const hn::ScalableTag<std::uint16_t> d16;
  const hn::Repartition<std::uint8_t, decltype(d16)> d8;  // 2N bytes
  const hn::Rebind<std::uint8_t, decltype(d16)> d8n;       // N bytes
  const hn::RebindToSigned<decltype(d16)> di16;
  const int N = static_cast<int>(hn::Lanes(d16));
  const auto low = hn::Set(d16, 0xff), two = hn::Set(d16, 2);
  auto pair_sums = [&](const std::uint8_t* row) {
    const auto v = hn::BitCast(d16, hn::LoadU(d8, row));
    return hn::Add(hn::And(v, low), hn::ShiftRight<8>(v));
  };
  int x = 0;
  for (; x + N <= w; x += N) {
    const auto s = hn::Add(hn::Add(pair_sums(a + 2 * x), pair_sums(b + 2 * x)), two);
    // at most 255: Highway 1.0.3 demotes from signed 16-bit lanes only
    hn::StoreU(hn::DemoteTo(d8n, hn::BitCast(di16, hn::ShiftRight<2>(s))), d8n, out + x);
  }
  halve_row_scalar(a, b, x, w, out);
#endif
}

}  // namespace sw::core::pyramid_rows::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace sw::core::pyramid_rows {
HWY_EXPORT(HalveRow);
void halve_row(const std::uint8_t* a, const std::uint8_t* b, int w, std::uint8_t* out) {
  HWY_DYNAMIC_DISPATCH(HalveRow)(a, b, w, out);
}
}  // namespace sw::core::pyramid_rows
#endif

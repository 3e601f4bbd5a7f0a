// Dispatched entry points to the SIMD kernels of kernels-inl.h, for the tests
// that hold each target against the scalar twins.
#include "kernels.hpp"

#include <algorithm>
#include <type_traits>

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "stereo/kernels.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "stereo/kernels-inl.h"
#include "stereo/byte_paths-inl.h"



HWY_BEFORE_NAMESPACE();
namespace sw::core::kern::HWY_NAMESPACE {
void PixelPathsN(int paths, const std::uint16_t* cost, const std::uint16_t* const* prev, const std::uint16_t* minq,
                 const std::uint16_t* p2, std::uint16_t p1, int w, std::uint16_t* const* out, std::uint16_t* mins,
                 std::uint16_t* sum) {
  if (paths == 4)
    PixelPaths<4>(cost, prev, minq, p2, p1, w, out, mins, sum);
  else
    PixelPaths<2>(cost, prev, minq, p2, p1, w, out, mins, sum);
}
void CostFull16N(const std::uint32_t* rrev0, const std::uint32_t* rrev1, std::uint32_t left0, std::uint32_t left1,
                 int words, std::uint16_t* cost) {
  if (words == 2)
    CostFull16<2>(rrev0, rrev1, left0, left1, cost);
  else
    CostFull16<1>(rrev0, rrev1, left0, left1, cost);
}
void CostFull8N(const std::uint32_t* rrev0, const std::uint32_t* rrev1, std::uint32_t left0, std::uint32_t left1,
                int words, std::uint16_t* cost) {
  if (words == 2)
    CostFull16<2, kUnit>(rrev0, rrev1, left0, left1, cost);
  else
    CostFull16<1, kUnit>(rrev0, rrev1, left0, left1, cost);
}
void BytePixelN(int g, const std::uint8_t* pred, const int* shift, const std::uint8_t* p2, std::uint8_t p1,
                  const std::uint8_t* cost, std::uint8_t* out, std::uint16_t* sum) {
#if HWY_TARGET != HWY_SCALAR
  auto run = [&](auto gc) {
    constexpr int G = decltype(gc)::value;
    const DN d;
    // as the sweep's buffers: aligned, in headroom (255 - value)
    alignas(64) std::uint8_t in[4 * G], res[4 * G], c[G];
    for (int i = 0; i < 4 * G; ++i) in[i] = static_cast<std::uint8_t>(255 - pred[i]);
    for (int i = 0; i < G; ++i) c[i] = static_cast<std::uint8_t>(255 - cost[i]);
    const std::uint32_t p4 = static_cast<std::uint32_t>(p2[0]) | static_cast<std::uint32_t>(p2[1]) << 8 |
                             static_cast<std::uint32_t>(p2[2]) << 16 | static_cast<std::uint32_t>(p2[3]) << 24;
    // the horizontal path's predecessor from memory too: the last vector
    const std::size_t last = 4 * G - hn::Lanes(d);
    (void)BytePixel<G>(d, in, hn::Load(d, in + last), pack_shifts(shift), p4, hn::Set(d, p1), c, res, sum);
    for (int i = 0; i < 4 * G; ++i) out[i] = static_cast<std::uint8_t>(255 - res[i]);
  };
  if (g == 8)
    run(std::integral_constant<int, 8>());
  else
    run(std::integral_constant<int, 16>());
#else
  byte_pixel_scalar(g, pred, shift, p2, p1, cost, out, sum);
#endif
}
void SelectGroup8N(const std::uint16_t* s, const std::int16_t* lo, SubpixelFit fit, unsigned uniq, int* d, float* v) {
#if HWY_TARGET != HWY_SCALAR && !HWY_HAVE_SCALABLE
  SelectGroup8(s, lo, fit, uniq, d, v);
#else
  select_group8_scalar(s, lo, fit, uniq, d, v);
#endif
}
void StepInputsN(const StepRow& r, const std::uint16_t* p2_by_step, const P2Formula& f, std::uint32_t* shifts,
                 std::uint32_t* p2s) {
#if HWY_TARGET != HWY_SCALAR
  StepInputs(r, p2_by_step, f, shifts, p2s);
#else
  (void)f;
  step_inputs_scalar(r, p2_by_step, shifts, p2s);
#endif
}
}  // namespace sw::core::kern::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace sw::core::kern {
HWY_EXPORT(CostWindow);
HWY_EXPORT(SelectWinner);
HWY_EXPORT(RightMin);
HWY_EXPORT(PixelPathsN);
HWY_EXPORT(SelectFull16);
HWY_EXPORT(CostFull16N);
HWY_EXPORT(CostFull8N);
HWY_EXPORT(SelectFull8);
HWY_EXPORT(BytePixelN);
HWY_EXPORT(StepInputsN);
HWY_EXPORT(SelectGroup8N);
HWY_EXPORT(MergeBanks);

void merge_banks(std::uint16_t* best, std::uint16_t* disp, std::size_t len, int banks) {
  HWY_DYNAMIC_DISPATCH(MergeBanks)(best, disp, len, banks);
}

void select_group8(const std::uint16_t* s, const std::int16_t* lo, SubpixelFit fit, unsigned uniq, int* d, float* v) {
  HWY_DYNAMIC_DISPATCH(SelectGroup8N)(s, lo, fit, uniq, d, v);
}

void step_inputs(const StepRow& r, const std::uint16_t* p2_by_step, const P2Formula& f, std::uint32_t* shifts,
                 std::uint32_t* p2s) {
  HWY_DYNAMIC_DISPATCH(StepInputsN)(r, p2_by_step, f, shifts, p2s);
}

void byte_pixel(int g, const std::uint8_t* pred, const int* shift, const std::uint8_t* p2, std::uint8_t p1,
                  const std::uint8_t* cost, std::uint8_t* out, std::uint16_t* sum) {
  HWY_DYNAMIC_DISPATCH(BytePixelN)(g, pred, shift, p2, p1, cost, out, sum);
}

void cost_window(const std::uint32_t* rrev0, const std::uint32_t* rrev1, std::uint32_t left0, std::uint32_t left1,
                 int words, int w, int valid_begin, int valid_end, std::uint16_t* cost) {
  HWY_DYNAMIC_DISPATCH(CostWindow)(rrev0, rrev1, left0, left1, words, w, valid_begin, valid_end, cost);
}
void cost_full16(const std::uint32_t* rrev0, const std::uint32_t* rrev1, std::uint32_t left0, std::uint32_t left1,
                 int words, std::uint16_t* cost) {
  HWY_DYNAMIC_DISPATCH(CostFull16N)(rrev0, rrev1, left0, left1, words, cost);
}
void pixel_paths(int paths, const std::uint16_t* cost, const std::uint16_t* const* prev, const std::uint16_t* minq,
                 const std::uint16_t* p2, std::uint16_t p1, int w, std::uint16_t* const* out, std::uint16_t* mins,
                 std::uint16_t* sum) {
  HWY_DYNAMIC_DISPATCH(PixelPathsN)(paths, cost, prev, minq, p2, p1, w, out, mins, sum);
}
Winner select_winner(const std::uint16_t* s, int w, int begin, int end) {
  return HWY_DYNAMIC_DISPATCH(SelectWinner)(s, w, begin, end);
}
void right_min(const std::uint16_t* s, int w, int begin, int end, int lo, std::uint16_t* best, std::uint16_t* disp) {
  HWY_DYNAMIC_DISPATCH(RightMin)(s, w, begin, end, lo, best, disp);
}
Winner select_full16(const std::uint16_t* s, int lo, std::uint16_t* best, std::uint16_t* disp) {
  return HWY_DYNAMIC_DISPATCH(SelectFull16)(s, lo, best, disp);
}
Winner select_full8(const std::uint16_t* s, int lo, std::uint16_t* best, std::uint16_t* disp) {
  return HWY_DYNAMIC_DISPATCH(SelectFull8)(s, lo, best, disp);
}
void cost_full8(const std::uint32_t* rrev0, const std::uint32_t* rrev1, std::uint32_t left0, std::uint32_t left1,
                int words, std::uint16_t* cost) {
  HWY_DYNAMIC_DISPATCH(CostFull8N)(rrev0, rrev1, left0, left1, words, cost);
}
}  // namespace sw::core::kern
#endif

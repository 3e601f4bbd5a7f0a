#pragma once
// A pixel's disparity from its window's winner (kern::Decision): the one
// definition, used pixel by pixel in the selection and by the scalar twin
// of the selection's vector kernel (kern::select_group8).
#include <limits>

#include "stereo/kernels.hpp"
#include "stereo/subpixel.hpp"

namespace sw::core::kern {

inline Decision decide(const Winner& wn, const std::uint16_t* s, int lo, int begin, int end, SubpixelFit fit,
                       unsigned uniq) {
  if (wn.index < 0 || (wn.second != kInf && 100u * wn.best > uniq * wn.second))
    return {-1, std::numeric_limits<float>::infinity()};
  const int k = wn.index;
  float frac = 0.0f;
  if (k - 1 >= begin && k + 1 < end) frac = subpixel_offset(fit, s[k - 1], s[k], s[k + 1]);
  return {lo + k, static_cast<float>(lo + k) + frac};
}

}  // namespace sw::core::kern

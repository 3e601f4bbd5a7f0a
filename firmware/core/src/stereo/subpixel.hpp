#pragma once
// Sub-pixel position of a cost minimum from the costs at d-1, d, d+1.
//
// The parabola fit pulls estimates towards whole pixels ("pixel locking",
// Shimizu & Okutomi 2001). For costs that grow linearly away from the
// minimum, as census/SAD-like costs do, the symmetric V fit (an equiangular
// line fit; see Haller & Nedevschi, "Design of interpolation functions for
// subpixel-accuracy stereo-vision systems", IEEE TIP 21(2), 2012, and
// Haller et al. 2010) is unbiased. The photometric refinement
// (refine.hpp) then removes what bias remains.
#include <algorithm>

#include "sw/core/stereo/sgm.hpp"

namespace sw::core {

inline float subpixel_offset(SubpixelFit fit, int cm, int c0, int cp) {
  switch (fit) {
    case SubpixelFit::kNone:
      return 0.0f;
    case SubpixelFit::kParabola: {
      const int den = cm + cp - 2 * c0;
      return den > 0 ? static_cast<float>(cm - cp) / static_cast<float>(2 * den) : 0.0f;
    }
    case SubpixelFit::kSymmetricV: {
      const int den = std::max(cm, cp) - c0;
      return den > 0 ? static_cast<float>(cm - cp) / static_cast<float>(2 * den) : 0.0f;
    }
  }
  return 0.0f;
}

}  // namespace sw::core

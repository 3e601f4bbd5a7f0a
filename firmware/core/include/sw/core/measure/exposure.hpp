#pragma once
// How well a frame is exposed: the share of its pixels clipped at full
// scale (a wet, shiny fill under the LEDs, sunlight in the bay) and of those
// so dark that the sensor's noise is all they hold (a dead LED, a lens
// cap). Matching fails on both: the field's health figures beside a result.
#include "sw/core/image/plane.hpp"

namespace sw::core {

// 8-bit full scale: a clipped pixel reads 255 and has lost its texture.
inline constexpr int kSaturatedLevel = 255;
// At or below 8 grey levels (3 % of full scale): the renderer's sensor noise
// (sim/scene.py: variance 1 + 0.05 I grey levels squared, 1.2 levels at 8)
// is a seventh of the signal or more there, and the census bits of a weakly
// lit surface's texture are mostly noise. The IMX296's own noise is not
// measured here.
inline constexpr int kDarkLevel = 8;

struct Exposure {
  double saturated = 0;  // share of the pixels at kSaturatedLevel
  double dark = 0;       // share of the pixels at or below kDarkLevel
};

// The shares over the whole frame; an empty frame reads 0 and 0.
[[nodiscard]] Exposure exposure(const Gray8& image);

// The worse of two frames' shares, each taken separately (the pair of one
// capture: either camera's fault spoils the match).
[[nodiscard]] Exposure worse(const Exposure& a, const Exposure& b);

}  // namespace sw::core

#include "sw/core/measure/sharpness.hpp"

#include <cstdlib>

#include "sw/core/error.hpp"

namespace sw::core {

GradientSums gradient_sums(const Gray8& im, const Gray8& use) {
  GradientSums s;
  for (int y = 1; y + 1 < im.height(); ++y)
    for (int x = 1; x + 1 < im.width(); ++x) {
      if (!use.at(x, y)) continue;
      s.gradient += std::abs(im.at(x + 1, y) - im.at(x - 1, y)) + std::abs(im.at(x, y + 1) - im.at(x, y - 1));
      s.brightness += im.at(x, y);
      ++s.pixels;
    }
  return s;
}

Sharpness sharpness(const Gray8& tare_image, const Gray8& load_image, const Gray8& use) {
  if (tare_image.width() != load_image.width() || tare_image.height() != load_image.height() ||
      use.width() != load_image.width() || use.height() != load_image.height())
    throw Error(ErrorCode::kSizeMismatch, "sharpness: the tare image, the load image and the mask differ in size");
  const GradientSums t = gradient_sums(tare_image, use), l = gradient_sums(load_image, use);
  Sharpness s;
  s.pixels = l.pixels;
  const double frame = static_cast<double>(load_image.width()) * load_image.height();
  s.known = static_cast<double>(l.pixels) >= kMinSharpnessShare * frame && t.gradient > 0 && l.brightness > 0;
  if (!s.known) return s;
  s.ratio = (static_cast<double>(l.gradient) / static_cast<double>(l.brightness)) /
            (static_cast<double>(t.gradient) / static_cast<double>(t.brightness));
  s.dirty = s.ratio < kDirtyWindowRatio;
  return s;
}

}  // namespace sw::core

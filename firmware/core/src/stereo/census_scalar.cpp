#include "census_window.hpp"

#include <cstring>

namespace sw::core {
namespace detail {

Gray8 pad_replicate(const Gray8& img, int rx, int ry) {
  Gray8 out(img.width() + 2 * rx, img.height() + 2 * ry, PlaneInit::kPixelsWritten);  // every pixel, below
  for (int y = 0; y < out.height(); ++y) {
    const int sy = std::clamp(y - ry, 0, img.height() - 1);
    const std::uint8_t* s = img.row(sy);
    std::uint8_t* d = out.row(y);
    // the row, then its end pixels replicated (a clamped index per pixel
    // does not vectorise and cost most of the census stage)
    std::memcpy(d + rx, s, static_cast<std::size_t>(img.width()));
    std::memset(d, s[0], static_cast<std::size_t>(rx));
    std::memset(d + rx + img.width(), s[img.width() - 1], static_cast<std::size_t>(rx));
  }
  return out;
}

}  // namespace detail

CensusImage census_scalar(const Gray8& img, CensusWindow window) {
  const int rx = detail::census_radius_x(window), ry = detail::census_radius_y(window);
  const Gray8 padded = detail::pad_replicate(img, rx, ry);
  const auto words = detail::census_words(window);
  CensusImage out;
  out.words = static_cast<int>(words.size());
  for (std::size_t k = 0; k < words.size(); ++k) {
    Plane<std::uint32_t>& plane = out.w[k];
    plane.reset(img.width(), img.height());
    for (int y = 0; y < img.height(); ++y) {
      for (int x = 0; x < img.width(); ++x) {
        const std::uint8_t c = padded.at(x + rx, y + ry);
        std::uint32_t code = 0;
        for (const auto& o : words[k]) code = (code << 1) | (padded.at(x + rx + o.dx, y + ry + o.dy) < c ? 1u : 0u);
        plane.at(x, y) = code;
      }
    }
  }
  return out;
}

}  // namespace sw::core

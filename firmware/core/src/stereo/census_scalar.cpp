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

void census_row_scalar(const std::uint8_t* centre, std::size_t stride, const Offset* offs, int n_offs, int x0, int x1,
                       std::uint32_t* out) {
  for (int x = x0; x < x1; ++x) {
    const std::uint8_t c = centre[x];
    std::uint32_t code = 0;
    for (int k = 0; k < n_offs; ++k) {
      const std::ptrdiff_t at = static_cast<std::ptrdiff_t>(offs[k].dy) * static_cast<std::ptrdiff_t>(stride) + x + offs[k].dx;
      code = (code << 1) | (centre[at] < c ? 1u : 0u);
    }
    out[x] = code;
  }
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
    for (int y = 0; y < img.height(); ++y)
      detail::census_row_scalar(padded.row(y + ry) + rx, padded.stride(), words[k].data(),
                                static_cast<int>(words[k].size()), 0, img.width(), plane.row(y));
  }
  return out;
}

}  // namespace sw::core

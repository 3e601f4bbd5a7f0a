#pragma once
// PNG through libpng, in memory and as files. OpenCV's imgcodecs cannot be
// installed for arm64 beside the amd64 OpenCV on Debian 12, and the box must
// read and write the same files as the laptop, so the firmware uses libpng on
// both. The encoders work in memory so that the service port can send a
// picture without writing it to the box's flash first.
#include <string>
#include <string_view>

#include "sw/core/image/plane.hpp"

namespace sw::core {

// Decodes 8- or 16-bit gray, gray+alpha, palette, RGB or RGBA; colour is
// converted to luma with the integer BT.601 weights (77, 150, 29)/256,
// 16-bit is reduced to its high byte. `name` only labels the error.
// Throws Error(kFormat).
[[nodiscard]] Gray8 decode_png_gray(std::string_view bytes, const std::string& name = "PNG data");
// The PNG file of an 8-bit gray image.
[[nodiscard]] std::string encode_png_gray(const Gray8& img);
// Interleaved RGB, 3 bytes per pixel, width*3 per row.
[[nodiscard]] std::string encode_png_rgb(const Plane<std::uint8_t>& rgb, int width);

// The same through files. Throws Error(kIo) when the file cannot be read or
// written, Error(kFormat) when its content is not a PNG image.
[[nodiscard]] Gray8 read_png_gray(const std::string& path);
void write_png_gray(const std::string& path, const Gray8& img);
void write_png_rgb(const std::string& path, const Plane<std::uint8_t>& rgb, int width);

}  // namespace sw::core

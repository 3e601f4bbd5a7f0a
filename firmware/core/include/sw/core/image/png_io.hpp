#pragma once
// PNG files through libpng. OpenCV's imgcodecs cannot be installed for arm64
// beside the amd64 OpenCV on Debian 12, and the box must read and write the
// same files as the laptop, so the firmware uses libpng on both.
#include <string>

#include "sw/core/image/plane.hpp"

namespace sw::core {

// Reads 8- or 16-bit gray, gray+alpha, RGB or RGBA; colour is converted to
// luma with the integer BT.601 weights (77, 150, 29)/256, 16-bit is reduced
// to its high byte. Throws Error(kIo | kFormat).
[[nodiscard]] Gray8 read_png_gray(const std::string& path);
void write_png_gray(const std::string& path, const Gray8& img);
// Interleaved RGB, 3 bytes per pixel, width*3 per row.
void write_png_rgb(const std::string& path, const Plane<std::uint8_t>& rgb, int width);

}  // namespace sw::core

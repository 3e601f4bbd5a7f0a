#pragma once
// The libgpiod backend: the lines spec read in gpiod_lines.cpp, the driver
// in gpiod_lines_v1.cpp for libgpiod 1.x (Debian 12 ships 1.6) or
// gpiod_lines_v2.cpp for 2.x (Debian 13 and Raspberry Pi OS trixie ship
// 2.2); CMake compiles the one that matches the library found.
#include <memory>
#include <string>

#include "sw/hal/lines.hpp"

namespace sw::hal {
// "CHIP:trigger=5/active-low,..." with CHIP a chip's kernel name, label or
// path, e.g. "gpiochip0:trigger=5/active-low,led=6/active-low,..." (the part after
// "gpiod:"; the wiring as parse_wiring reads it).
std::unique_ptr<Lines> make_gpiod_lines(const std::string& spec, std::string& error);

// The driver of the chip with that kernel name, label or path, described as
// `name`; nullptr when there is none (gpiod_lines_v1.cpp or _v2.cpp).
std::unique_ptr<LineDriver> open_gpiod_driver(const std::string& chip, const std::string& name);
}  // namespace sw::hal

#pragma once
// Float32 PFM, Middlebury convention (FORMATS.md): "Pf", width height, scale
// -1 (little endian), rows bottom to top, +inf where the disparity is unknown.
#include <string>

#include "sw/core/image/plane.hpp"

namespace sw::core {

[[nodiscard]] std::string encode_pfm(const Disparity& disp);  // the file's bytes
void write_pfm(const std::string& path, const Disparity& disp);
[[nodiscard]] Disparity read_pfm(const std::string& path);

}  // namespace sw::core

#include "sw/core/image/pfm.hpp"

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include "sw/core/error.hpp"

namespace sw::core {

static_assert(std::endian::native == std::endian::little, "PFM writer assumes a little-endian host");

std::string encode_pfm(const Disparity& disp) {
  std::string out = "Pf\n" + std::to_string(disp.width()) + ' ' + std::to_string(disp.height()) + "\n-1\n";
  const std::size_t row = sizeof(float) * static_cast<std::size_t>(disp.width());
  out.reserve(out.size() + row * static_cast<std::size_t>(disp.height()));
  for (int y = disp.height() - 1; y >= 0; --y) out.append(reinterpret_cast<const char*>(disp.row(y)), row);
  return out;
}

void write_pfm(const std::string& path, const Disparity& disp) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw Error(ErrorCode::kIo, "cannot open " + path + " for writing");
  const std::string bytes = encode_pfm(disp);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw Error(ErrorCode::kIo, "write failed: " + path);
}

Disparity read_pfm(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::kIo, "cannot open " + path);
  std::string magic;
  int w = 0, h = 0;
  double scale = 0;
  in >> magic >> w >> h >> scale;
  if (!in || magic != "Pf") throw Error(ErrorCode::kFormat, path + ": not a one-channel PFM (expected 'Pf')");
  if (w <= 0 || h <= 0 || w > 65536 || h > 65536) throw Error(ErrorCode::kFormat, path + ": bad PFM size");
  if (scale >= 0) throw Error(ErrorCode::kFormat, path + ": big-endian PFM is not supported");
  in.get();  // the single whitespace byte after the scale
  Disparity disp(w, h);
  for (int y = h - 1; y >= 0; --y) {
    in.read(reinterpret_cast<char*>(disp.row(y)), static_cast<std::streamsize>(sizeof(float) * static_cast<std::size_t>(w)));
    if (!in) throw Error(ErrorCode::kFormat, path + ": truncated PFM data");
  }
  return disp;
}

}  // namespace sw::core

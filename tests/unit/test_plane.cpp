#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>

#include "sw/core/image/plane.hpp"

namespace sw::core {
namespace {

// Every byte of a plane's buffer: the rows with their pads, then the slack.
template <typename T>
std::size_t buffer_bytes(const Plane<T>& p) {
  return p.stride() * sizeof(T) * static_cast<std::size_t>(p.height()) + kRowAlignBytes;
}

// A plane whose pixels its producer writes still has zero pads and slack,
// even in memory a previous plane left dirty: vector loads past a row's end
// (census, the refinement's rows) must read the same bytes every frame.
TEST(Plane, PixelsWrittenPlaneZeroesPadsOfDirtyMemory) {
  constexpr int kW = 1001, kH = 8;  // 4004-byte rows: 28 bytes of pad each; small enough for the heap, not mmap
  for (int round = 0; round < 20; ++round) {
    {
      Plane<std::uint32_t> dirty(kW, kH);
      std::memset(dirty.row(0), 0xAB, buffer_bytes(dirty));
    }
    const Plane<std::uint32_t> p(kW, kH, PlaneInit::kPixelsWritten);
    ASSERT_GT(p.stride(), static_cast<std::size_t>(kW));
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(p.row(0));
    const std::size_t row_bytes = p.stride() * sizeof(std::uint32_t);
    for (int y = 0; y < kH; ++y)
      for (std::size_t b = kW * sizeof(std::uint32_t); b < row_bytes; ++b)
        ASSERT_EQ(bytes[static_cast<std::size_t>(y) * row_bytes + b], 0) << "row " << y << " pad byte " << b;
    for (std::size_t b = 0; b < kRowAlignBytes; ++b)
      ASSERT_EQ(bytes[row_bytes * kH + b], 0) << "slack byte " << b;
  }
}

TEST(Plane, DefaultPlaneIsAllZero) {
  {
    Plane<float> dirty(333, 5);
    std::memset(dirty.row(0), 0xCD, buffer_bytes(dirty));
  }
  const Plane<float> p(333, 5);
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(p.row(0));
  for (std::size_t b = 0; b < buffer_bytes(p); ++b) ASSERT_EQ(bytes[b], 0) << "byte " << b;
}

}  // namespace
}  // namespace sw::core

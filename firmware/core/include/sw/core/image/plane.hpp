#pragma once
// A 2-D array of pixels with rows padded for vector loads.
//
// Rows start on 64-byte boundaries and the buffer ends with one extra
// 64-byte block of slack, so a SIMD kernel may load a full vector starting at
// any pixel of a row without reading outside the allocation (Highway's
// hwy/contrib/image does the same).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <new>
#include <span>

#include "sw/core/util/large_buffer.hpp"

namespace sw::core {

inline constexpr std::size_t kRowAlignBytes = 64;

template <typename T>
class Plane {
 public:
  Plane() = default;
  Plane(int width, int height) { reset(width, height); }

  void reset(int width, int height) {
    width_ = width;
    height_ = height;
    const std::size_t row_bytes = static_cast<std::size_t>(width) * sizeof(T);
    const std::size_t padded = (row_bytes + kRowAlignBytes - 1) / kRowAlignBytes * kRowAlignBytes;
    stride_ = padded / sizeof(T);
    const std::size_t bytes = padded * static_cast<std::size_t>(height) + kRowAlignBytes;
    data_ = LargeBuffer<std::uint8_t>(bytes);
    std::memset(static_cast<void*>(data_.data()), 0, bytes);
  }

  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }
  [[nodiscard]] std::size_t stride() const { return stride_; }  // in elements
  [[nodiscard]] bool empty() const { return data_.data() == nullptr; }

  T* row(int y) { return base() + static_cast<std::size_t>(y) * stride_; }
  const T* row(int y) const { return base() + static_cast<std::size_t>(y) * stride_; }
  T& at(int x, int y) { return row(y)[x]; }
  const T& at(int x, int y) const { return row(y)[x]; }

  void fill(T value) {
    for (int y = 0; y < height_; ++y) {
      T* r = row(y);
      for (int x = 0; x < width_; ++x) r[x] = value;
    }
  }

 private:
  T* base() { return reinterpret_cast<T*>(data_.data()); }
  const T* base() const { return reinterpret_cast<const T*>(data_.data()); }
  int width_ = 0;
  int height_ = 0;
  std::size_t stride_ = 0;
  LargeBuffer<std::uint8_t> data_;  // 64-byte aligned (2 MB for large planes)
};

using Gray8 = Plane<std::uint8_t>;
using Disparity = Plane<float>;

}  // namespace sw::core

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
    // Ordinary heap memory, not huge pages: planes come and go every frame,
    // and 2 MB-aligned blocks are rarely served from freed memory, so each
    // one faulted in (and the kernel cleared) fresh pages: measured as a
    // quarter of `measure` at 1.6 MP.
    data_.reset(static_cast<std::uint8_t*>(::operator new[](bytes, std::align_val_t{kRowAlignBytes})));
    std::memset(static_cast<void*>(data_.get()), 0, bytes);
  }

  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }
  [[nodiscard]] std::size_t stride() const { return stride_; }  // in elements
  [[nodiscard]] bool empty() const { return data_ == nullptr; }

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
  struct AlignedDelete {
    void operator()(std::uint8_t* p) const { ::operator delete[](p, std::align_val_t{kRowAlignBytes}); }
  };
  T* base() { return reinterpret_cast<T*>(data_.get()); }
  const T* base() const { return reinterpret_cast<const T*>(data_.get()); }
  int width_ = 0;
  int height_ = 0;
  std::size_t stride_ = 0;
  std::unique_ptr<std::uint8_t[], AlignedDelete> data_;
};

using Gray8 = Plane<std::uint8_t>;
using Disparity = Plane<float>;

}  // namespace sw::core

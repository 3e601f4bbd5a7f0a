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

// What a fresh plane holds. kPixelsWritten is for a producer that writes
// every pixel before anything reads one (census, the sweeps' selection, the
// refinement): zeroing an image-sized buffer it overwrites anyway took a
// third of the census stage at 1.6 MP (2.5 -> 1.8 ms without). Row pads
// and the slack are zeroed either way, so a vector load past a row's end
// reads defined bytes.
enum class PlaneInit { kZero, kPixelsWritten };

template <typename T>
class Plane {
 public:
  Plane() = default;
  Plane(int width, int height, PlaneInit init = PlaneInit::kZero) { reset(width, height, init); }

  void reset(int width, int height, PlaneInit init = PlaneInit::kZero) {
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
    std::uint8_t* b = data_.get();
    if (init == PlaneInit::kZero) {
      std::memset(b, 0, bytes);
      return;
    }
    if (padded > row_bytes)
      for (std::size_t y = 0; y < static_cast<std::size_t>(height); ++y)
        std::memset(b + padded * y + row_bytes, 0, padded - row_bytes);
    std::memset(b + padded * static_cast<std::size_t>(height), 0, kRowAlignBytes);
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

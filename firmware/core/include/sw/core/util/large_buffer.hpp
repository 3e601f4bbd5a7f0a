#pragma once
// Uninitialised storage for large arrays (cost volumes, images), aligned to
// 2 MB. It used to ask for transparent huge pages (MADV_HUGEPAGE); measured
// on the 2-core build machine, a one-shot `measure` at 1.6 MP matched in
// 189 ms without them and 228 ms with them (first touch of a huge page is
// slower there), and a matcher that keeps its workspace saw no difference.
#include <cstddef>
#include <cstdlib>
#include <new>

namespace sw::core {

inline constexpr std::size_t kHugePage = 2u << 20;

inline void* large_alloc(std::size_t bytes) {
  if (bytes < kHugePage) {
    void* p = ::operator new[](bytes, std::align_val_t{64});
    return p;
  }
  const std::size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
  void* p = std::aligned_alloc(kHugePage, rounded);
  if (!p) throw std::bad_alloc();
  return p;
}

inline void large_free(void* p, std::size_t bytes) {
  if (!p) return;
  if (bytes < kHugePage)
    ::operator delete[](p, std::align_val_t{64});
  else
    std::free(p);
}

template <typename T>
class LargeBuffer {
 public:
  LargeBuffer() = default;
  explicit LargeBuffer(std::size_t n) : n_(n), p_(static_cast<T*>(large_alloc(n * sizeof(T)))) {}
  ~LargeBuffer() { large_free(p_, n_ * sizeof(T)); }
  LargeBuffer(LargeBuffer&& o) noexcept : n_(o.n_), p_(o.p_) { o.p_ = nullptr; o.n_ = 0; }
  LargeBuffer& operator=(LargeBuffer&& o) noexcept {
    if (this != &o) {
      large_free(p_, n_ * sizeof(T));
      n_ = o.n_;
      p_ = o.p_;
      o.p_ = nullptr;
      o.n_ = 0;
    }
    return *this;
  }
  LargeBuffer(const LargeBuffer&) = delete;
  LargeBuffer& operator=(const LargeBuffer&) = delete;
  T* data() { return p_; }
  const T* data() const { return p_; }
  [[nodiscard]] std::size_t size() const { return n_; }

 private:
  std::size_t n_ = 0;
  T* p_ = nullptr;
};

}  // namespace sw::core

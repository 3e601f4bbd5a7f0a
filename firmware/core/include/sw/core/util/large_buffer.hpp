#pragma once
// Uninitialised storage for large arrays (cost volumes, images), backed by
// transparent huge pages where the kernel offers them: a 60 MB volume is
// otherwise ~15000 page faults on first touch, which dominated the matcher's
// run-to-run jitter. Only memory advice, no device: allowed in core.
#include <sys/mman.h>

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
  (void)madvise(p, rounded, MADV_HUGEPAGE);  // advice only: failure is harmless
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

#pragma once
// A std::vector whose resize() leaves new elements uninitialised (default-
// initialised, for trivial types: no write at all), for image-sized buffers
// that are written in full right after they are sized. Value-initialising
// them meant one extra pass over 6 MB per buffer per frame at 1.6 MP.
#include <memory>
#include <type_traits>
#include <vector>

namespace sw::core {

template <class T>
struct DefaultInitAllocator : std::allocator<T> {
  static_assert(std::is_trivially_default_constructible_v<T>);
  template <class U>
  struct rebind {
    using other = DefaultInitAllocator<U>;
  };
  DefaultInitAllocator() = default;
  template <class U>
  explicit DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}
  // construct() without arguments default-initialises; with arguments (a
  // fill value, a copy) it does what std::allocator does.
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};

template <class T>
using UninitVector = std::vector<T, DefaultInitAllocator<T>>;

}  // namespace sw::core

// UninitVector<T>: a std::vector whose resize(n) / vector(n) leave new trivial elements
// unwritten (default-initialised) instead of zeroing them.
//
// Why: zeroing a large array before a parallel kernel writes it is a serial pass over the
// memory, and it is also where the pages are first touched (faulted in). Leaving it to the
// kernel makes that work parallel and puts each page on the core that produces it. Use it
// only where every element is written before it is read; resize(n, value) still fills.
#pragma once
#include <memory>
#include <utility>
#include <vector>

namespace vseg {

template <class T>
struct DefaultInitAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = DefaultInitAllocator<U>;
  };
  DefaultInitAllocator() noexcept = default;
  template <class U>
  DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}
  template <class U>
  void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
    ::new (static_cast<void*>(p)) U;  // default-initialisation: no write for trivial U
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};

template <class T>
using UninitVector = std::vector<T, DefaultInitAllocator<T>>;

}  // namespace vseg

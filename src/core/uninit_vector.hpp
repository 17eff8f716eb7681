// Allocators for the project's big flat arrays (tet arrays, coordinates, voxels).
//
// PageAllocator<T>: std::allocator, except that blocks of >= 4 MiB are aligned to 2 MiB and
//   marked for transparent huge pages (Linux madvise). A fresh array is then faulted in
//   2 MiB instead of 4 KiB pages: up to 512 times fewer page faults, and fewer TLB misses.
//   Where a fault is expensive (virtual machines) this is measurable in the system time of
//   a Delaunay build (paper/delaunay_measurements.md). Reserved capacity
//   that is never written still costs no memory, up to the last 2 MiB page touched.
// DefaultInitAllocator<T>: a PageAllocator whose value-less construction (vector(n),
//   resize(n)) default-initialises, i.e. leaves trivial elements unwritten.
//
// Why leave elements unwritten: zeroing a large array before a parallel kernel writes it is
// a serial pass over the memory, and it is also where the pages are first touched. Leaving
// it to the kernel makes that work parallel and puts each page on the core that produces
// it. Use UninitVector only where every element is written before it is read;
// resize(n, value), assign, insert and copies still write values.
#pragma once
#include <cstddef>
#include <memory>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

namespace vseg {

void* allocate_pages(std::size_t bytes);                     // core/uninit_vector.cpp
void deallocate_pages(void* p, std::size_t bytes) noexcept;  // bytes as allocated

template <class T>
struct PageAllocator : std::allocator<T> {
  using value_type = T;
  template <class U>
  struct rebind {
    using other = PageAllocator<U>;
  };
  PageAllocator() noexcept = default;
  template <class U>
  PageAllocator(const PageAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) {
    if (n > std::size_t(-1) / sizeof(T)) throw std::bad_array_new_length();
    return static_cast<T*>(allocate_pages(n * sizeof(T)));
  }
  void deallocate(T* p, std::size_t n) noexcept { deallocate_pages(p, n * sizeof(T)); }
  template <class U>
  bool operator==(const PageAllocator<U>&) const noexcept {
    return true;
  }
};

template <class T>
struct DefaultInitAllocator : PageAllocator<T> {  // allocate, deallocate, == inherited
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
using UninitVector = std::vector<T, DefaultInitAllocator<T>>;  // resize(n) leaves new slots unwritten
template <class T>
using PagedVector = std::vector<T, PageAllocator<T>>;  // a std::vector on huge pages when big

}  // namespace vseg

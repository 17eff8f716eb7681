#include "core/uninit_vector.hpp"

#include <cstdint>
#include <cstdlib>

#include "core/memory.hpp"

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace vseg {

namespace {
constexpr std::size_t HUGE_PAGE = std::size_t(2) << 20;
constexpr std::size_t HUGE_MIN = std::size_t(4) << 20;  // smaller blocks: plain operator new
}  // namespace

// Big blocks are mapped directly: mmap a 2 MiB-aligned range (over-map by one huge page and
// unmap the unaligned ends), ask for huge pages, and unmap on release. Going around malloc
// keeps a freed block from staying resident in the heap (malloc's adaptive mmap threshold
// would serve blocks below 32 MiB from the heap after the first free), so peak RSS is what
// the arrays alive at the time use.
namespace {
void* map_pages(std::size_t bytes) {
  const std::size_t rounded = (bytes + HUGE_PAGE - 1) / HUGE_PAGE * HUGE_PAGE;
#if defined(__linux__) && defined(MAP_ANONYMOUS)
  void* raw = mmap(nullptr, rounded + HUGE_PAGE, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) throw std::bad_alloc();
  const std::uintptr_t base = reinterpret_cast<std::uintptr_t>(raw);
  const std::uintptr_t aligned = (base + HUGE_PAGE - 1) / HUGE_PAGE * HUGE_PAGE;
  if (aligned > base) munmap(raw, aligned - base);
  const std::uintptr_t end = base + rounded + HUGE_PAGE;
  if (end > aligned + rounded) munmap(reinterpret_cast<void*>(aligned + rounded), end - aligned - rounded);
  void* p = reinterpret_cast<void*>(aligned);
#if defined(MADV_HUGEPAGE)
  madvise(p, rounded, MADV_HUGEPAGE);  // a hint: without huge pages it is a plain mapping
#endif
  return p;
#else
  void* p = std::aligned_alloc(HUGE_PAGE, rounded);
  if (!p) throw std::bad_alloc();
  return p;
#endif
}
}  // namespace

// Blocks from HUGE_MIN up are counted against the memory ceiling (core/memory.hpp): a
// request beyond it throws Error with the figures before anything is mapped.
void* allocate_pages(std::size_t bytes) {
  if (bytes < HUGE_MIN) return ::operator new(bytes);
  reserve_memory(bytes);
  try {
    return map_pages(bytes);
  } catch (...) {
    release_memory(bytes);
    throw;
  }
}

void deallocate_pages(void* p, std::size_t bytes) noexcept {
  if (bytes < HUGE_MIN) {
    ::operator delete(p);
    return;
  }
  release_memory(bytes);
#if defined(__linux__) && defined(MAP_ANONYMOUS)
  munmap(p, (bytes + HUGE_PAGE - 1) / HUGE_PAGE * HUGE_PAGE);
#else
  std::free(p);
#endif
}

}  // namespace vseg

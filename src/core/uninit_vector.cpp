#include "core/uninit_vector.hpp"

#include <cstdlib>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace vseg {

namespace {
constexpr std::size_t HUGE_PAGE = std::size_t(2) << 20;
constexpr std::size_t HUGE_MIN = std::size_t(4) << 20;  // smaller blocks: plain operator new
}  // namespace

void* allocate_pages(std::size_t bytes) {
  if (bytes < HUGE_MIN) return ::operator new(bytes);
  const std::size_t rounded = (bytes + HUGE_PAGE - 1) / HUGE_PAGE * HUGE_PAGE;
  void* p = std::aligned_alloc(HUGE_PAGE, rounded);
  if (!p) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  madvise(p, rounded, MADV_HUGEPAGE);  // a hint: without huge pages it is a plain allocation
#endif
  return p;
}

void deallocate_pages(void* p, std::size_t bytes) noexcept {
  if (bytes < HUGE_MIN)
    ::operator delete(p);
  else
    std::free(p);
}

}  // namespace vseg

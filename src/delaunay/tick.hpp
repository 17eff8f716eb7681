// A cheap monotonic tick counter for per-phase accounting (the time-stamp counter on x86-64,
// ~20 cycles a read; steady_clock nanoseconds elsewhere). Ticks are only ever used as
// proportions of a wall-clock interval, so their unit does not matter.
#pragma once
#include <cstdint>

#if defined(__x86_64__) || defined(_M_X64)
#include <x86intrin.h>
namespace vseg {
inline std::uint64_t tick() { return __rdtsc(); }
}  // namespace vseg
#else
#include <chrono>
namespace vseg {
inline std::uint64_t tick() {
  return std::uint64_t(std::chrono::steady_clock::now().time_since_epoch().count());
}
}  // namespace vseg
#endif

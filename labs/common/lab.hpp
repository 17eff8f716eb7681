// What every lab shares: the exception of the skeletons' unwritten functions, and a clock.
//
// A student skeleton's function body is `throw NotImplemented("name")`: the lab compiles, and
// each step that calls the function fails with "not implemented: name" (labs/run shows it).
#pragma once
#include <chrono>
#include <stdexcept>
#include <string>

namespace lab {

struct NotImplemented : std::logic_error {
  explicit NotImplemented(const std::string& function) : std::logic_error("not implemented: " + function) {}
};

// Seconds of wall time since construction (benchmarks report medians of several runs).
struct Stopwatch {
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  double seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); }
};

}  // namespace lab

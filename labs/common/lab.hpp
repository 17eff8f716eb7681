// What every lab shares: the exception of the skeletons' unwritten functions, a clock, the
// random generator of the tests and benchmarks, and the median of three runs.
//
// A student skeleton's function body is `throw NotImplemented("name")`: the lab compiles, and
// each step that calls the function fails with "not implemented: name" (labs/run shows it).
#pragma once
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "cluster/samples.hpp"

namespace lab {

struct NotImplemented : std::logic_error {
  explicit NotImplemented(const std::string& function) : std::logic_error("not implemented: " + function) {}
};

// Seconds of wall time since construction (benchmarks report medians of several runs).
struct Stopwatch {
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  double seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); }
};

// The engine's SplitMix64 (cluster/samples.hpp: the same numbers on every machine and
// compiler; the tests' inputs and the figures quoted in the READMEs depend on it), with
// normal deviates.
struct Rng : vseg::cluster::SplitMix64 {
  using SplitMix64::SplitMix64;
  double normal() {  // Box-Muller; the two draws in this order
    const double u1 = uniform(), u2 = uniform();
    return std::sqrt(-2 * std::log(1 - u1)) * std::cos(6.283185307179586 * u2);
  }
};

// The median of three runs of f, in seconds.
template <class F>
double median_of_3(F f) {
  double t[3];
  for (double& x : t) {
    Stopwatch w;
    f();
    x = w.seconds();
  }
  std::sort(t, t + 3);
  return t[1];
}

}  // namespace lab

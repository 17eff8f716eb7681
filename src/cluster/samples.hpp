// Samples for clustering: n feature vectors of dimension d in one flat row-major buffer,
// sample i = x[i*d .. i*d + d), with optional non-negative weights w[i] (a tet's voxel
// count); w == nullptr means every weight is 1.
//
// Deterministic parallel reductions: loops over samples run in fixed chunks of
// kSampleChunk samples; each chunk sums into its own slot and the slots are added in chunk
// order afterwards. The floating-point result therefore does not depend on the number of
// OpenMP threads or on the schedule (tests check 1 thread == 2 threads bit for bit).
#pragma once
#include <cstddef>
#include <cstdint>

namespace vseg::cluster {

struct SampleView {
  const double* x = nullptr;  // n * d
  const double* w = nullptr;  // n, or nullptr for unit weights
  std::size_t n = 0;
  int d = 0;
  double weight(std::size_t i) const { return w ? w[i] : 1.0; }
  const double* row(std::size_t i) const { return x + i * std::size_t(d); }
};

inline constexpr std::size_t kSampleChunk = 4096;
// Below this many chunks the loops run on one thread (the result is the same either way;
// fork/join costs more than the work on a loaded 2-core machine).
inline constexpr std::size_t kMinParallelChunks = 8;
inline std::size_t sample_chunks(std::size_t n) { return (n + kSampleChunk - 1) / kSampleChunk; }

// SplitMix64: a small, portable generator so seeds give the same numbers everywhere.
struct SplitMix64 {
  std::uint64_t s;
  explicit SplitMix64(std::uint64_t seed) : s(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }  // [0, 1)
};

// Throws vseg::Error naming `what` when the view is malformed (null data, d < 1, negative
// or non-finite weights, non-finite features, zero or overflowing total weight, features so
// large that W d (2 max|x|)^2 overflows: the weighted squared distances every method sums).
void validate_samples(const SampleView& s, const char* what);

}  // namespace vseg::cluster
